#pragma once
// Progress on the terminal: one line redrawn in place at most twice a second,
// on the terminal the process started with (io/console.hpp), so it never
// reaches a batch log or DIR/run.log. Silent when there is no terminal.
#include <chrono>
#include <cstdint>
#include <string>

namespace shearcell {

class StatusLine {
public:
    StatusLine();
    ~StatusLine();
    StatusLine(const StatusLine&) = delete;
    StatusLine& operator=(const StatusLine&) = delete;

    // True when a redraw is wanted now: a terminal, and half a second since the
    // last draw (a clock read; call it as often as convenient).
    [[nodiscard]] bool due();
    void draw(const std::string& text);
    // Erases the line, so that what is printed next starts on a clean line.
    void clear();

private:
    int fd_;
    bool drawn_ = false;
    std::chrono::steady_clock::time_point last_;
};

// A fixed number of steps: percent, ETA and grain-steps/s.
class Progress {
public:
    Progress(std::int64_t total_steps, std::size_t grains);
    void update(std::int64_t steps_done);
    void done() { line_.clear(); }

private:
    std::int64_t total_;
    std::size_t grains_;
    std::chrono::steady_clock::time_point start_;
    StatusLine line_;
};

// The ETA of a settle (a phase that ends when the kinetic energy falls below
// a tolerance): from its mean exponential decay rate since the phase began.
class SettleEta {
public:
    void start(std::int64_t step, double kinetic);
    // Seconds left at the wall-clock rate so far; a negative value when the
    // energy has not decayed yet (no estimate).
    [[nodiscard]] double seconds_left(std::int64_t step, double kinetic, double tolerance) const;

private:
    std::int64_t step0_ = 0;
    double log_ke0_ = 0.0;
    std::chrono::steady_clock::time_point t0_;
};

// "42 s", "3.5 min", "2.1 h".
[[nodiscard]] std::string duration_text(double seconds);

}  // namespace shearcell
