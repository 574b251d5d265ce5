#include "shearcell/core/threads.hpp"

#include "shearcell/core/error.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fmt/format.h>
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

}  // namespace

int default_threads() { return chosen > 0 ? chosen : from_environment(); }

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
