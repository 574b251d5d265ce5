#pragma once
// Where a run's messages go. Every line the process prints to stdout and
// stderr can also be copied into a log file (`shearcell run` copies into
// DIR/run.log, appending), like `2>&1 | tee -a DIR/run.log` but with stdout
// and stderr kept apart on the terminal, so a batch job's messages are in its
// run directory whatever the batch system does with its output. The
// progress lines (io/progress.hpp) are drawn on the terminal the process
// started with and never reach the log.
#include <filesystem>

namespace shearcell {

// From now until the process exits, also copy fds 1 and 2 into `file`
// (created, or appended to; a symlink is refused). A second call ends the
// copy into the first file. The copy is complete when the process exits
// normally (the last lines are drained at exit).
void copy_output_to(const std::filesystem::path& file);

// The terminal fd of the process's original stderr, or -1 when stderr was
// not a terminal when the process started (a batch log, a pipe, CI).
[[nodiscard]] int terminal_fd();

}  // namespace shearcell
