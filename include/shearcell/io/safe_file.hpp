#pragma once
// How every output file is written, so that a failure (a full disk, a kill at
// any moment, a link planted in the run directory) never replaces a good file
// with a bad one: the data go to NAME.tmp, created exclusively and without
// following a link; it is closed with its status checked and fsynced; only
// then is it renamed over NAME (and the directory fsynced). Every error is an
// InputError naming the file.
#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace shearcell {

// A new, empty regular file at `path`, opened for writing (O_CREAT | O_EXCL |
// O_NOFOLLOW | O_CLOEXEC); returns its fd. A regular file already there (a
// stale NAME.tmp) is removed first; a symbolic link or anything else that is
// not a regular file is refused, and left alone.
[[nodiscard]] int create_new_file(const std::filesystem::path& path);

// Writes all of [data, data + size) to fd, retrying short writes and EINTR;
// false on an error (errno says which).
[[nodiscard]] bool write_all(int fd, const char* data, std::size_t size);

// fsync(2) the file; an InputError naming it when that fails.
void sync_file(const std::filesystem::path& path);
// fsync(2) the directory, best effort (some file systems refuse it).
void sync_dir(const std::filesystem::path& dir);

// sync_file(tmp), rename(2) it over `final`, sync_dir. The rename is atomic:
// `final` is the old file or the new one, never a part.
void publish(const std::filesystem::path& tmp, const std::filesystem::path& final);

// The file's size, refusing what is not a regular file (a FIFO, a device,
// a directory: reading one could block or never end) and what is larger than
// `limit` bytes; `what` names the input in the message.
[[nodiscard]] std::uintmax_t checked_input_size(const std::filesystem::path& path, std::uintmax_t limit,
                                                const char* what);

}  // namespace shearcell
