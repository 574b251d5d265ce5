#pragma once
// Thin RAII layer over the HDF5 C API: every hid_t is owned by a Handle whose
// deleter matches its kind, so error paths leak nothing. Only what shearcell
// needs: groups, attributes, fixed-size datasets and extendible 1-D columns.
// Errors throw InputError naming the file and object, with HDF5's own message.
// <hdf5.h> stays out of this header: hid_t is std::int64_t in HDF5 >= 1.10
// (checked by a static_assert in hdf5_file.cpp).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace shearcell::h5 {

// Shared ownership of one HDF5 identifier; the last copy calls `closer`
// (H5Fclose, H5Gclose, H5Dclose, ...). An empty Handle owns nothing.
class Handle {
public:
    using Closer = int (*)(std::int64_t);
    Handle() = default;
    Handle(std::int64_t id, Closer closer);
    [[nodiscard]] std::int64_t get() const;
    explicit operator bool() const;
    // The identifier, which this handle and its copies no longer close.
    [[nodiscard]] std::int64_t release();
private:
    struct Owned;
    std::shared_ptr<Owned> id_;
};

class File;

// A group (or the file's root group). Names are paths relative to it ("a/b");
// missing intermediate groups are created by create_group and write*.
class Group {
public:
    Group() = default;
    Group(Handle h, std::filesystem::path file, std::string path);

    [[nodiscard]] Group create_group(const std::string& name) const;
    [[nodiscard]] Group open_group(const std::string& name) const;
    // True if a link `name` (any depth) exists; false, not an error, when an
    // intermediate group is missing.
    [[nodiscard]] bool exists(const std::string& name) const;
    // Names of the direct members (groups and datasets), in name order.
    [[nodiscard]] std::vector<std::string> members() const;
    // Unlinks a member (its space in the file is not reclaimed).
    void remove(const std::string& name) const;

    // Attributes of this group. Setting an existing attribute replaces it.
    // Strings are variable-length UTF-8; integers int64; arrays 1-D.
    void set_attr(const std::string& name, const std::string& value) const;
    void set_attr(const std::string& name, const char* value) const { set_attr(name, std::string(value)); }
    void set_attr(const std::string& name, double value) const;
    void set_attr(const std::string& name, std::int64_t value) const;
    // Without this, set_attr(name, 1) would be ambiguous between double and int64.
    void set_attr(const std::string& name, int value) const { set_attr(name, std::int64_t{value}); }
    void set_attr(const std::string& name, const std::vector<double>& values) const;
    void set_attr(const std::string& name, const std::vector<std::uint8_t>& values) const;
    [[nodiscard]] std::string attr_string(const std::string& name) const;
    [[nodiscard]] double attr_double(const std::string& name) const;
    [[nodiscard]] std::int64_t attr_int(const std::string& name) const;
    [[nodiscard]] std::vector<double> attr_doubles(const std::string& name) const;
    [[nodiscard]] std::vector<std::int64_t> attr_ints(const std::string& name) const;  // any integer type

    // String attributes of a member dataset or group (a column's `unit`).
    void set_attr_of(const std::string& object, const std::string& name, const std::string& value) const;
    [[nodiscard]] std::string attr_string_of(const std::string& object, const std::string& name) const;

    // Scalar string dataset (variable-length UTF-8).
    void write_string(const std::string& name, const std::string& text) const;
    [[nodiscard]] std::string read_string(const std::string& name) const;

    // Row-major arrays: rows x cols (cols = 1 writes a 1-D dataset).
    void write(const std::string& name, const std::vector<double>& data, std::size_t rows, std::size_t cols) const;
    void write(const std::string& name, const std::vector<std::int64_t>& data, std::size_t rows, std::size_t cols) const;
    void write(const std::string& name, const std::vector<std::uint8_t>& data) const;
    // Whole dataset, flattened row-major. read_doubles accepts any numeric
    // type; read_ints only integer types (no silent truncation of floats).
    [[nodiscard]] std::vector<double> read_doubles(const std::string& name) const;
    [[nodiscard]] std::vector<std::int64_t> read_ints(const std::string& name) const;
    [[nodiscard]] std::vector<std::size_t> shape(const std::string& name) const;

    // Extendible, chunked 1-D double column, created empty; append grows it.
    void create_column(const std::string& name, std::size_t chunk = 1024) const;
    void append(const std::string& name, const std::vector<double>& values) const;

    [[nodiscard]] const std::filesystem::path& file() const { return file_; }
    [[nodiscard]] const std::string& path() const { return path_; }
    [[nodiscard]] std::int64_t id() const { return h_.get(); }

private:
    [[nodiscard]] std::string child(const std::string& name) const;  // object path for messages
    Handle h_;
    std::filesystem::path file_;
    std::string path_;
};

class File {
public:
    enum class Mode { create_truncate, read_only, read_write };
    // Throws InputError naming `path`: missing file, "not a readable HDF5 file"
    // (garbage, truncated), or creation failure.
    File(const std::filesystem::path& path, Mode mode);
    [[nodiscard]] Group root() const { return root_; }
    [[nodiscard]] const std::filesystem::path& path() const { return path_; }
    void flush() const;
    // Flushes and closes the file, checking both: an InputError naming the
    // file (with HDF5's reason: "No space left on device") if either fails.
    // A writer calls it before it renames the file into place; the destructor
    // closes too, but cannot report. Afterwards the File is closed for good.
    void close();
private:
    std::filesystem::path path_;
    Handle h_;
    Group root_;  // declared after h_ so it is closed first
};

}  // namespace shearcell::h5
