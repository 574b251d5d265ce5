// core/interrupt.hpp
#include "shearcell/core/interrupt.hpp"

#include <csignal>
#include <fmt/format.h>

namespace shearcell {

namespace {

volatile std::sig_atomic_t received = 0;

extern "C" void record_signal(int sig) { received = sig; }

}  // namespace

Interrupted::Interrupted(int signal, const std::string& detail)
    : std::runtime_error(fmt::format("interrupted by {}{}", signal_name(signal), detail)), signal_(signal) {}

void install_interrupt_handlers() {
    struct sigaction sa {};
    sa.sa_handler = record_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

int interrupt_signal() { return received; }

void clear_interrupt() { received = 0; }

void check_interrupt() {
    if (const int s = received; s != 0) throw Interrupted(s);
}

std::string signal_name(int signal) {
    return signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : fmt::format("signal {}", signal);
}

}  // namespace shearcell
