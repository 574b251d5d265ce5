#include "shearcell/io/console.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/safe_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <memory>
#include <poll.h>
#include <thread>
#include <unistd.h>
#include <utility>

namespace shearcell {

namespace {

// fds 1 and 2 are pipes; a thread copies each to the original fd and to the log.
class OutputCopy {
public:
    explicit OutputCopy(const std::filesystem::path& file) {
        log_ = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC | O_NOFOLLOW, 0644);
        if (log_ < 0)
            throw InputError(fmt::format("{}: cannot open the run's log: {}", file.string(), std::strerror(errno)));
        std::fflush(stdout);
        std::fflush(stderr);
        for (int k = 0; k < 2; ++k) {
            int p[2];
            if (::pipe2(p, O_CLOEXEC) != 0) {
                const int e = errno;
                for (int j = 0; j < k; ++j) ::dup2(original_[j], j + 1);
                close_all();
                throw InputError(fmt::format("cannot copy the output into {}: pipe: {}", file.string(), std::strerror(e)));
            }
            read_[k] = p[0];
            original_[k] = ::fcntl(k + 1, F_DUPFD_CLOEXEC, 3);
            ::dup2(p[1], k + 1);  // fd 1 or 2 now writes into the pipe
            ::close(p[1]);
        }
        pump_ = std::thread([this] { pump(); });
    }

    ~OutputCopy() {
        std::fflush(stdout);
        std::fflush(stderr);
        // fds 1 and 2 back to the originals: that closes the pipes' last write
        // ends, so the pump drains what is left and ends.
        for (int k = 0; k < 2; ++k)
            if (original_[k] >= 0) ::dup2(original_[k], k + 1);
        pump_.join();
        close_all();
    }

    OutputCopy(const OutputCopy&) = delete;
    OutputCopy& operator=(const OutputCopy&) = delete;

private:
    void close_all() {
        for (int* fd : {&log_, &read_[0], &read_[1], &original_[0], &original_[1]})
            if (*fd >= 0) ::close(std::exchange(*fd, -1));
    }

    void pump() {
        pollfd fds[2] = {{read_[0], POLLIN, 0}, {read_[1], POLLIN, 0}};
        int open = 2;
        char buf[1 << 14];
        while (open > 0) {
            if (::poll(fds, 2, -1) < 0) {
                if (errno == EINTR) continue;
                return;
            }
            for (int k = 0; k < 2; ++k) {
                if (fds[k].fd < 0 || fds[k].revents == 0) continue;
                const ssize_t r = ::read(fds[k].fd, buf, sizeof buf);
                if (r < 0 && errno == EINTR) continue;
                if (r <= 0) {  // the write end is closed: this stream is done
                    fds[k].fd = -1;
                    --open;
                    continue;
                }
                const auto n = static_cast<std::size_t>(r);
                (void)write_all(original_[k], buf, n);  // the terminal or the batch system's file
                (void)write_all(log_, buf, n);
            }
        }
    }

    int log_ = -1;
    int read_[2] = {-1, -1};
    int original_[2] = {-1, -1};  // what fds 1 and 2 were
    std::thread pump_;
};

std::unique_ptr<OutputCopy>& output_copy() {
    static std::unique_ptr<OutputCopy> copy;  // destroyed at exit, after main's last message
    return copy;
}

}  // namespace

void copy_output_to(const std::filesystem::path& file) {
    (void)terminal_fd();  // decided before fd 2 becomes a pipe
    output_copy().reset();  // the copy into an earlier log ends here
    output_copy() = std::make_unique<OutputCopy>(file);
}

int terminal_fd() {
    static const int fd = ::isatty(2) ? ::fcntl(2, F_DUPFD_CLOEXEC, 3) : -1;
    return fd;
}

}  // namespace shearcell
