// `mpirun -n K shearcell ensemble FILE` (app/ensemble.hpp): rank 0 keeps the
// manifest and hands out one member at a time; ranks 1 .. K-1 each run the
// member they are given (with the engine's threads) and ask for the next, so
// long and short members share the ranks. Every rank reads the same files:
// the directory must be on a file system they all see (as on a cluster).
// Built only with MPI (CMake's FindMPI: libopenmpi-dev).
#include "shearcell/app/ensemble.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/core/interrupt.hpp"

#include <chrono>
#include <fmt/format.h>
#include <mpi.h>
#include <optional>
#include <thread>

namespace shearcell {

namespace {

constexpr int kAsk = 1;   // worker -> 0: {finished member or -1, 0}
constexpr int kGive = 2;  // 0 -> worker: the member to run, or -1: stop

// Rank 0: answers every worker's asks until the queue is empty and each has
// been told to stop. With no `run` (its set-up failed), or after an error
// here (kept in `error`), every ask gets a stop: no rank is left waiting.
void hand_out(EnsembleRun* run, int workers, std::exception_ptr& error) {
    std::vector<std::optional<std::chrono::steady_clock::time_point>> started;
    if (run != nullptr) started.resize(run->ensemble().members.size());
    for (int active = workers; active > 0;) {
        long msg[2] = {-1, 0};
        MPI_Status status;
        // Not a blocking MPI_Recv: OpenMPI's spins, and rank 0 would take a
        // core from the workers (mpirun -n K on K cores).
        MPI_Request request;
        MPI_Irecv(msg, 2, MPI_LONG, MPI_ANY_SOURCE, kAsk, MPI_COMM_WORLD, &request);
        for (int done = 0;;) {
            MPI_Test(&request, &done, &status);
            if (done != 0) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        long give = -1;
        try {
            if (run != nullptr && msg[0] >= 0) {
                const auto i = static_cast<std::size_t>(msg[0]);
                run->finished(i, std::chrono::duration<double>(std::chrono::steady_clock::now() - *started[i]).count());
            }
            give = run != nullptr && interrupt_signal() == 0 ? run->next() : -1;
        } catch (...) {
            error = std::current_exception();
            run = nullptr;
        }
        if (give >= 0) started[static_cast<std::size_t>(give)] = std::chrono::steady_clock::now();
        MPI_Send(&give, 1, MPI_LONG, status.MPI_SOURCE, kGive, MPI_COMM_WORLD);
        if (give < 0) --active;
    }
}

void work(const Ensemble& ens, const std::filesystem::path& dir) {
    long msg[2] = {-1, 0};
    for (;;) {
        MPI_Send(msg, 2, MPI_LONG, 0, kAsk, MPI_COMM_WORLD);
        long member = -1;
        MPI_Recv(&member, 1, MPI_LONG, 0, kGive, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (member < 0) return;
        try {
            (void)run_member(dir / ens.members.at(static_cast<std::size_t>(member)).name);
        } catch (const std::exception& e) {  // rank 0 marks it failed; this rank goes on
            fmt::print(stderr, "ensemble: rank could not run member {}: {}\n", member, e.what());
        }
        msg[0] = member;
    }
}

}  // namespace

int run_ensemble_mpi(const Ensemble& ens, const std::filesystem::path& dir, bool resume) {
    MPI_Init(nullptr, nullptr);
    int rank = 0, size = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    int code = 0;
    std::exception_ptr error;
    if (rank == 0) {
        std::optional<EnsembleRun> run;
        try {
            run.emplace(ens, dir, resume);
            fmt::print("ensemble: MPI, {} ranks: rank 0 hands out the members, {} run them\n", size,
                       size > 1 ? fmt::format("{} others", size - 1) : std::string("it also"));
            if (size == 1)
                for (long i; (i = run->next()) >= 0;) {
                    const auto t0 = std::chrono::steady_clock::now();
                    const MemberState st = run_member(run->member_dir(static_cast<std::size_t>(i)));
                    run->finished(static_cast<std::size_t>(i),
                                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                                  st.message);
                }
        } catch (...) {
            error = std::current_exception();
            run.reset();
        }
        hand_out(run ? &*run : nullptr, size - 1, error);
        if (run && !error) code = run->summary();
        if (interrupt_signal() != 0) {
            fmt::print("ensemble: interrupted by {}; continue with the same mpirun line and --resume\n",
                       signal_name(interrupt_signal()));
            code = 128 + interrupt_signal();
        }
    } else {
        work(ens, dir);
    }
    MPI_Finalize();
    if (error) std::rethrow_exception(error);
    return code;
}

}  // namespace shearcell
