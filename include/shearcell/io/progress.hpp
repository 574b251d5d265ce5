#pragma once
// A progress line on stderr for long runs: percent, ETA and grain-steps/s,
// redrawn at most twice a second. Silent when stderr is not a terminal, so logs
// and CI output stay clean.
#include <chrono>
#include <cstdint>

namespace shearcell {

class Progress {
public:
    Progress(std::int64_t total_steps, std::size_t grains);
    ~Progress();
    void update(std::int64_t steps_done);
    // Ends the line (so what is printed next starts on its own line).
    void done();

private:
    std::int64_t total_;
    std::size_t grains_;
    bool enabled_;
    bool drawn_ = false;
    std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace shearcell
