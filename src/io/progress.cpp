#include "shearcell/io/progress.hpp"

#include <cstdio>
#include <fmt/format.h>
#include <unistd.h>

namespace shearcell {

Progress::Progress(std::int64_t total_steps, std::size_t grains)
    : total_(total_steps),
      grains_(grains),
      enabled_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

Progress::~Progress() { done(); }

void Progress::done() {
    if (drawn_) std::fputc('\n', stderr);
    drawn_ = false;
}

void Progress::update(std::int64_t done) {
    if (!enabled_ || total_ <= 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(500) && done < total_) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0.0 ? static_cast<double>(done) / elapsed : 0.0;  // steps/s
    const double eta = rate > 0.0 ? static_cast<double>(total_ - done) / rate : 0.0;
    fmt::print(stderr, "\r{:5.1f} %  step {}/{}  ETA {:.0f} s  {:.3g} grain-steps/s   ",
               100.0 * static_cast<double>(done) / static_cast<double>(total_), done, total_, eta,
               rate * static_cast<double>(grains_));
    std::fflush(stderr);
    drawn_ = true;
}

}  // namespace shearcell
