#include "shearcell/core/threads.hpp"

#include "shearcell/core/error.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <fmt/format.h>
#include <mutex>
#include <thread>
#include <pthread.h>
#include <sched.h>
#include <vector>

namespace shearcell {

namespace {

constexpr int max_threads = 1024;
int chosen = 0;  // 0: not set

int from_environment() {
    const char* s = std::getenv("OMP_NUM_THREADS");
    if (s == nullptr) return 1;
    int n = 0;
    const char* end = s + std::strlen(s);
    const auto r = std::from_chars(s, end, n);
    // OpenMP allows a list ("4,2" for nested levels): the first entry counts.
    if (r.ec != std::errc{} || (r.ptr != end && *r.ptr != ',') || n < 1) return 1;
    return n > max_threads ? max_threads : n;
}


// The team. Thread 0 is whoever calls run_team; the others are the pool's,
// started on first use and kept for the process. A pass: the caller stores
// the job, bumps `epoch`, runs share 0, and waits until `done` counts every
// pool thread. A waiting pool thread spins on `epoch`, then yields the core
// between looks, for team_spin_seconds in all, then sleeps on it
// (std::atomic::wait: a futex), and the caller wakes sleepers only when there
// are any, so passes in a row cost a few cache-line moves.
void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}

// A waiting thread spins (about 19 ns a `pause` here), then yields the core
// each time round (a yield costs about 1.1 us on this VM, and returns at once
// when nobody else wants the core). A team no larger than the CPUs this
// process may use spins about 20 us first: the waits inside a step are mostly
// shorter. A larger team yields after about 1 us, since the thread it waits
// for may need the very core it spins on: a cell run on 3 threads on the
// 2-core machine took 97 s in its test with 4096 spins first, 16 s with 64.
// A wait that lasts beyond wait_yield_seconds of yields sleeps (a futex): a
// yielding thread keeps its core busy, so where another process holds the
// other core, the thread waited for stays queued behind it for the scheduler's
// slices, while a sleeping one leaves its core idle and the kernel moves the
// thread waited for onto it. Measured, a two-thread L = 13 cycle beside one
// busy process: 21.9 s with yields only, 20.0 s so, against 5.8 s alone (and
// 6.3 s on one thread): a team beside other work still loses most of its time.
constexpr int spins_fitting = 1024, spins_oversubscribed = 64;
constexpr double wait_yield_seconds = 50e-6;

int usable_cpus() {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) != 0) return static_cast<int>(std::thread::hardware_concurrency());
    return CPU_COUNT(&set);
}

// Waits until ready() holds, which only a change of `word` can make true:
// `spins` pauses, then yields, then sleeps on `word`, counted in `sleepers`;
// whoever changes word calls wake() after.
template <class Word, class Ready>
void wait_until(int spins, std::atomic<Word>& word, std::atomic<int>& sleepers, Ready&& ready) {
    using clock = std::chrono::steady_clock;
    clock::time_point t0{};
    for (int k = 0; !ready(); ++k) {
        if (k < spins) {
            cpu_relax();
            continue;
        }
        std::this_thread::yield();
        if ((k & 15) != 15) continue;
        const clock::time_point now = clock::now();
        if (t0 == clock::time_point{}) t0 = now;
        if (now - t0 < std::chrono::duration<double>(wait_yield_seconds)) continue;
        sleepers.fetch_add(1);  // seq_cst, paired with wake()'s change and check
        for (Word w = word.load(); !ready(); w = word.load()) word.wait(w);
        sleepers.fetch_sub(1);
        return;
    }
}

// After a seq_cst change of `word`: wakes the threads asleep in wait_until.
template <class Word>
void wake(std::atomic<Word>& word, const std::atomic<int>& sleepers) {
    if (sleepers.load() > 0) word.notify_all();
}

class Pool {
public:
    Pool() = default;
    Pool(const Pool&) = delete;
    Pool& operator=(const Pool&) = delete;

    std::mutex& busy() { return busy_; }

    // Under busy(): runs job on `threads` threads, this one as thread 0.
    void run(int threads, detail::TeamJob job);
    void barrier();

private:
    void grow(int workers);
    void work(int index, std::uint32_t seen);

    std::mutex busy_;
    std::vector<std::thread> threads_;
    std::atomic<int> members_{1};  // threads_ and the caller (read by the waiting threads)
    int cpus_ = std::max(usable_cpus(), 1);
    // The pass: one cache line, so a waiting thread gets it with the epoch.
    alignas(64) std::atomic<std::uint32_t> epoch_{0};
    int team_ = 1;
    int spins_ = spins_fitting;  // of every wait in this pass
    detail::TeamJob job_{};
    alignas(64) std::atomic<int> sleepers_{0};
    alignas(64) std::atomic<int> waiters_{0};  // asleep in a join or a barrier (wait_until)
    alignas(64) std::atomic<int> done_{0};
    alignas(64) std::atomic<int> arrived_{0};
    alignas(64) std::atomic<std::uint32_t> generation_{0};
};

thread_local TeamPlace here{};         // where the running pass put this thread
thread_local Pool* here_pool = nullptr;  // its pool, for team_barrier

void Pool::grow(int workers) {
    threads_.reserve(static_cast<std::size_t>(workers));
    while (static_cast<int>(threads_.size()) < workers) {
        const int index = static_cast<int>(threads_.size()) + 1;
        threads_.emplace_back([this, index, e = epoch_.load()] { work(index, e); });
        threads_.back().detach();  // sleeps at exit; the process ends it
        members_.store(index + 1, std::memory_order_relaxed);
    }
}

// Every pool thread answers every pass (done_), so none lags a pass behind
// and reads a later pass's job as its own.
void Pool::work(int index, std::uint32_t seen) {
    for (;;) {
        const auto t0 = std::chrono::steady_clock::now();
        const std::chrono::duration<double> spin(team_spin_seconds);
        std::uint32_t e = seen;
        const int spins = members_.load(std::memory_order_relaxed) > cpus_ ? spins_oversubscribed : spins_fitting;
        for (int k = 0; (e = epoch_.load(std::memory_order_acquire)) == seen; ++k) {
            if (k < spins) {
                cpu_relax();
                continue;
            }
            std::this_thread::yield();
            if ((k & 15) == 15 && std::chrono::steady_clock::now() - t0 > spin) {
                sleepers_.fetch_add(1);  // seq_cst, paired with run()'s bump and check
                while ((e = epoch_.load()) == seen) epoch_.wait(seen);
                sleepers_.fetch_sub(1);
                break;
            }
        }
        seen = e;
        if (index >= team_) {
            done_.fetch_add(1);
            wake(done_, waiters_);
            continue;
        }
        here = {static_cast<std::size_t>(index), static_cast<std::size_t>(team_)};
        here_pool = this;
        try {
            job_.call(job_.context, here);
        } catch (...) {
            std::terminate();  // as an exception leaving an OpenMP region
        }
        here = {};
        here_pool = nullptr;
        done_.fetch_add(1);
        wake(done_, waiters_);
    }
}

void Pool::run(int threads, detail::TeamJob job) {
    grow(threads - 1);
    job_ = job;
    team_ = threads;
    spins_ = threads > cpus_ ? spins_oversubscribed : spins_fitting;
    done_.store(0, std::memory_order_relaxed);
    epoch_.fetch_add(1);  // seq_cst: a thread going to sleep either sees it or is seen below
    if (sleepers_.load() > 0) epoch_.notify_all();
    here = {0, static_cast<std::size_t>(threads)};
    here_pool = this;
    struct Join {
        Pool& p;
        int others;
        ~Join() {
            here = {};
            here_pool = nullptr;
            wait_until(p.spins_, p.done_, p.waiters_, [&] { return p.done_.load(std::memory_order_acquire) == others; });
        }
    } join{*this, static_cast<int>(threads_.size())};
    job.call(job.context, here);
}

void Pool::barrier() {
    const std::uint32_t g = generation_.load(std::memory_order_acquire);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == team_) {
        arrived_.store(0, std::memory_order_relaxed);
        generation_.fetch_add(1);
        wake(generation_, waiters_);
        return;
    }
    wait_until(spins_, generation_, waiters_, [&] { return generation_.load(std::memory_order_acquire) != g; });
}

// The process's pool. A forked child has none of its parent's threads: it
// starts its own. The parent's is never touched again; it stays reachable from
// `retired_pools` (so a leak checker does not count it).
std::atomic<Pool*> current_pool{nullptr};
std::vector<Pool*>* retired_pools = nullptr;

void retire_after_fork() {
    Pool* p = current_pool.exchange(nullptr);
    if (p == nullptr) return;
    if (retired_pools == nullptr) retired_pools = new std::vector<Pool*>();
    retired_pools->push_back(p);
}

Pool& pool() {
    Pool* p = current_pool.load(std::memory_order_acquire);
    if (p != nullptr) return *p;
    static std::mutex guard;
    const std::lock_guard lock(guard);
    if ((p = current_pool.load()) == nullptr) {
        static const int registered = pthread_atfork(nullptr, nullptr, retire_after_fork);
        (void)registered;
        p = new Pool();
        current_pool.store(p, std::memory_order_release);
    }
    return *p;
}

}  // namespace

TeamPlace team_place() { return here; }

void team_barrier() {
    if (here.team > 1) here_pool->barrier();
}

namespace {

// All shares on this thread: one thread, a pass inside a pass, or another
// thread's pass holding the team. Inside a pass, this thread's place is the
// inner team's ({0, 1}, so team_barrier() waits for nobody) until it returns.
void run_alone(detail::TeamJob job) {
    struct Restore {
        TeamPlace outer = here;
        ~Restore() { here = outer; }
    } restore;
    here = TeamPlace{};
    job.call(job.context, here);
}

}  // namespace

void detail::run_team(int threads, TeamJob job) {
    if (threads <= 1 || here_pool != nullptr) return run_alone(job);
    Pool& p = pool();
    std::unique_lock lock(p.busy(), std::try_to_lock);
    if (!lock.owns_lock()) return run_alone(job);
    p.run(threads, job);
}

int default_threads() { return chosen > 0 ? chosen : from_environment(); }

namespace {
std::atomic<bool> adapt_passes{true};
}  // namespace

bool adaptive_threads() { return adapt_passes.load(std::memory_order_relaxed); }

void set_adaptive_threads(bool on) { adapt_passes.store(on, std::memory_order_relaxed); }

void set_default_threads(int n) {
    if (n < 1 || n > max_threads) throw InputError(fmt::format("--threads {}: must be 1 to {}", n, max_threads));
    chosen = n;
}

double region_overhead_seconds(int threads, int repeats) {
    // Passes of two blocks with nothing in them: what blocked() costs beyond its work.
    repeats = std::max(repeats, 1);
    const auto pass = [threads] {
        (void)blocked<int>(2 * grain_block, threads, [](std::size_t, std::size_t) { return 0; });
    };
    pass();  // the thread pool starts on the first region
    std::vector<double> times;
    for (int r = 0; r < 5; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        for (int k = 0; k < repeats; ++k) pass();
        times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats);
    }
    std::sort(times.begin(), times.end());
    return times[times.size() / 2];
}

}  // namespace shearcell
