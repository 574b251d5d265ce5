#include "shearcell/io/safe_file.hpp"

#include "shearcell/core/error.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

namespace shearcell {

int create_new_file(const std::filesystem::path& path) {
    struct stat st {};
    if (::lstat(path.c_str(), &st) == 0) {
        if (S_ISLNK(st.st_mode))
            throw InputError(fmt::format("{} is a symbolic link; refusing to write through it (remove it)",
                                         path.string()));
        if (!S_ISREG(st.st_mode))
            throw InputError(fmt::format("{} exists and is not a regular file; refusing to replace it",
                                         path.string()));
        if (::unlink(path.c_str()) != 0 && errno != ENOENT)
            throw InputError(fmt::format("cannot remove the stale {}: {}", path.string(), std::strerror(errno)));
    }
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0)
        throw InputError(fmt::format("cannot create {}: {}{}", path.string(), std::strerror(errno),
                                     errno == EEXIST ? " (another process made it just now)" : ""));
    return fd;
}

bool write_all(int fd, const char* data, std::size_t size) {
    while (size > 0) {
        const ssize_t w = ::write(fd, data, size);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return false;
        data += w;
        size -= static_cast<std::size_t>(w);
    }
    return true;
}

void sync_file(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0 || ::fsync(fd) != 0) {
        const int e = errno;
        if (fd >= 0) ::close(fd);
        throw InputError(fmt::format("{}: cannot sync to disk: {}", path.string(), std::strerror(e)));
    }
    ::close(fd);
}

void sync_dir(const std::filesystem::path& dir) {
    const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd >= 0) {
        (void)::fsync(fd);  // best effort: some file systems refuse it on directories
        ::close(fd);
    }
}

void publish(const std::filesystem::path& tmp, const std::filesystem::path& final) {
    sync_file(tmp);
    if (::rename(tmp.c_str(), final.c_str()) != 0)
        throw InputError(fmt::format("cannot rename {} to {}: {}", tmp.string(), final.string(), std::strerror(errno)));
    sync_dir(final.parent_path());
}

std::uintmax_t checked_input_size(const std::filesystem::path& path, std::uintmax_t limit, const char* what) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        throw InputError(fmt::format("{}: cannot read {}: {}", path.string(), what, std::strerror(errno)));
    if (!S_ISREG(st.st_mode))
        throw InputError(fmt::format("{}: {} is not a regular file ({}); give a file", path.string(), what,
                                     S_ISFIFO(st.st_mode)  ? "a FIFO"
                                     : S_ISDIR(st.st_mode) ? "a directory"
                                     : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device"
                                                                                   : "a special file"));
    const auto size = static_cast<std::uintmax_t>(st.st_size);
    if (size > limit)
        throw InputError(fmt::format("{}: {} is {:.3g} MB, more than the {:.3g} MB this reader takes", path.string(),
                                     what, static_cast<double>(size) / 1e6, static_cast<double>(limit) / 1e6));
    return size;
}

}  // namespace shearcell
