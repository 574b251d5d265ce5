#pragma once
// The process's thread count for the engine's threaded passes (the contact
// forces, contact/pair_loop.hpp). Results do not depend on it, to the bit, so
// it is not a config key: a run resumed on another machine size continues the
// same trajectory. `--threads T` (run, validate, bench) sets it; otherwise
// OMP_NUM_THREADS if it holds a positive integer; otherwise 1.
namespace shearcell {

[[nodiscard]] int default_threads();
// Sets the count for engines made from now on (EngineSettings::threads = 0);
// InputError unless 1 <= n <= 1024.
void set_default_threads(int n);

}  // namespace shearcell
