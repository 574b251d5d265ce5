#include "shearcell/io/progress.hpp"

#include "shearcell/io/console.hpp"
#include "shearcell/io/safe_file.hpp"

#include <cmath>
#include <fmt/format.h>
#include <unistd.h>

namespace shearcell {

namespace {

using Clock = std::chrono::steady_clock;

void write_text(int fd, const std::string& s) {
    (void)write_all(fd, s.data(), s.size());  // a terminal that went away: progress is not worth an error
}

}  // namespace

StatusLine::StatusLine() : fd_(terminal_fd()), last_(Clock::now()) {}

StatusLine::~StatusLine() { clear(); }

bool StatusLine::due() {
    if (fd_ < 0) return false;
    return Clock::now() - last_ >= std::chrono::milliseconds(500);
}

void StatusLine::draw(const std::string& text) {
    if (fd_ < 0) return;
    last_ = Clock::now();
    write_text(fd_, "\r\x1b[K" + text);  // carriage return, erase to the end of the line
    drawn_ = true;
}

void StatusLine::clear() {
    if (!drawn_) return;
    write_text(fd_, "\r\x1b[K");
    drawn_ = false;
    // The next draw waits a moment, so a line printed just now (stdout may
    // reach the terminal through the log's copy) is not run into.
    last_ = Clock::now() - std::chrono::milliseconds(400);
}

Progress::Progress(std::int64_t total_steps, std::size_t grains)
    : total_(total_steps), grains_(grains), start_(Clock::now()) {}

void Progress::update(std::int64_t done) {
    if (total_ <= 0 || !line_.due()) return;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rate = elapsed > 0.0 ? static_cast<double>(done) / elapsed : 0.0;  // steps/s
    const double eta = rate > 0.0 ? static_cast<double>(total_ - done) / rate : 0.0;
    line_.draw(fmt::format("{:5.1f} %  step {}/{}  ETA {}  {:.3g} grain-steps/s",
                           100.0 * static_cast<double>(done) / static_cast<double>(total_), done, total_,
                           duration_text(eta), rate * static_cast<double>(grains_)));
}

void SettleEta::start(std::int64_t step, double kinetic) {
    step0_ = step;
    log_ke0_ = std::log(std::max(kinetic, 1e-300));
    t0_ = Clock::now();
}

double SettleEta::seconds_left(std::int64_t step, double kinetic, double tolerance) const {
    if (step <= step0_ || !(kinetic > 0.0) || !(tolerance > 0.0)) return -1.0;
    if (kinetic <= tolerance) return 0.0;
    const auto steps = static_cast<double>(step - step0_);
    const double decay = (log_ke0_ - std::log(kinetic)) / steps;  // per step
    if (!(decay > 0.0)) return -1.0;
    const double per_step = std::chrono::duration<double>(Clock::now() - t0_).count() / steps;
    return std::log(kinetic / tolerance) / decay * per_step;
}

std::string duration_text(double s) {
    return s < 120 ? fmt::format("{:.0f} s", s) : s < 7200 ? fmt::format("{:.1f} min", s / 60)
                                                           : fmt::format("{:.1f} h", s / 3600);
}

}  // namespace shearcell
