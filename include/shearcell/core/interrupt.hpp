#pragma once
// SIGINT and SIGTERM (Ctrl-C, a batch system's end of job): the handler only
// records the signal; the step loops (the cell protocol, the deposit, box
// runs) look at it between steps and throw Interrupted, so the run ends at a
// step boundary with its rows written and its status "interrupted". A cell
// run in a shear cycle first finishes the cycle and writes a checkpoint
// there (a second signal stops it at once); it resumes exactly from its last
// checkpoint (app/run.cpp). The command exits 128 + the signal (130, 143).
#include <stdexcept>
#include <string>

namespace shearcell {

class Interrupted : public std::runtime_error {
public:
    // `detail` continues the message "interrupted by SIGTERM".
    explicit Interrupted(int signal, const std::string& detail = {});
    [[nodiscard]] int signal() const { return signal_; }
    [[nodiscard]] int exit_code() const { return 128 + signal_; }

private:
    int signal_;
};

// Installs the handler for SIGINT and SIGTERM (the CLI does, for run and ensemble).
void install_interrupt_handlers();
// The signal received since the handlers were installed, or 0.
[[nodiscard]] int interrupt_signal();
// Forgets the signal received (so a second one can be told from the first).
void clear_interrupt();
// Throws Interrupted if a signal was received.
void check_interrupt();
// "SIGINT", "SIGTERM", or "signal N".
[[nodiscard]] std::string signal_name(int signal);

}  // namespace shearcell
