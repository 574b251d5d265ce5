#include "shearcell/io/hdf5_file.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/safe_file.hpp"
#include "hdf5_raw.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <type_traits>
#include <unistd.h>
#include <utility>

namespace shearcell::h5 {

// The public header spells hid_t and the closers' signature without <hdf5.h>.
static_assert(std::is_same_v<hid_t, std::int64_t>, "HDF5 >= 1.10 is required (hid_t must be int64_t)");
static_assert(std::is_same_v<herr_t, int>, "Handle::Closer assumes herr_t is int");

namespace {

// Two HDF5 macros are C casts; spell them once here so the rest of the file is
// clean under -Wold-style-cast even when HDF5 is not included as a system header.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
constexpr hid_t all = H5S_ALL;
constexpr std::size_t variable_length = H5T_VARIABLE;
#pragma GCC diagnostic pop

// Set when an HDF5 call failed (a full disk, a damaged file): HDF5 may keep
// a file it could not write open, and its library shutdown at exit then
// crashes on it (HDF5 1.10.8: H5F__close_cb, H5G_close), so the shutdown is
// skipped; the OS reclaims the rest. Our files are closed by their handles
// before exit either way.
bool a_close_failed = false;

void shut_down() {
    if (!a_close_failed) H5close();
}

// HDF5 prints its error stack to stderr by default; we report it in the
// exception instead, so silence the printing once, before the first call.
// The library's own exit handler is replaced by shut_down.
void quiet_errors() {
    [[maybe_unused]] static const bool done = [] {
        H5dont_atexit();  // before any other HDF5 call
        std::atexit(shut_down);
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
        return true;
    }();
}

herr_t close_file(hid_t id) {
    const herr_t rc = H5Fclose(id);
    if (rc < 0) a_close_failed = true;
    return rc;
}

herr_t collect(unsigned /*n*/, const H5E_error2_t* err, void* data) {
    auto& entries = *static_cast<std::vector<std::string>*>(data);
    if (err->desc == nullptr || *err->desc == '\0') return 0;
    std::string desc = err->desc;
    for (char& c : desc)
        if (c == '\n') c = ' ';
    entries.push_back(std::move(desc));
    return 0;
}

// The current error stack, cleared so it does not leak into the next error.
// The full chain is long; its outermost entry says what failed ("unable to
// open file") and its innermost why ("truncated file: eof = ...").
std::string stack_message() {
    std::vector<std::string> entries;
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect, &entries);
    H5Eclear2(H5E_DEFAULT);
    if (entries.empty()) return {};
    if (entries.size() == 1) return entries.front();
    return entries.front() + (entries.size() > 2 ? ": ...: " : ": ") + entries.back();
}

// The system's reason when HDF5's stack quotes one (": No space left on
// device"), to put up front; empty otherwise.
std::string system_reason(const std::string& hdf) {
    const auto at = hdf.find("error message = '");
    if (at == std::string::npos) return {};
    const auto from = at + 17, to = hdf.find('\'', from);
    return to == std::string::npos ? std::string() : ": " + hdf.substr(from, to - from);
}

// `object` is empty for errors about the file as a whole.
[[noreturn]] void fail(const std::filesystem::path& file, const std::string& object, const std::string& what) {
    a_close_failed = true;
    const std::string hdf = stack_message();
    throw InputError(fmt::format("{}: {}{}{}{}", file.string(), object.empty() ? "" : object + ": ", what,
                                 system_reason(hdf),
                                 hdf.empty() ? "" : " (HDF5: " + hdf + ")"));
}

struct Where {
    const std::filesystem::path& file;
    std::string object;
};

hid_t check_id(hid_t id, const Where& w, const char* what) {
    if (id < 0) fail(w.file, w.object, what);
    return id;
}
void check(herr_t rc, const Where& w, const char* what) {
    if (rc < 0) fail(w.file, w.object, what);
}
Handle own(hid_t id, Handle::Closer closer, const Where& w, const char* what) {
    return {check_id(id, w, what), closer};
}

hsize_t to_hsize(std::size_t n) { return static_cast<hsize_t>(n); }

Handle vlen_utf8_type(const Where& w) {
    Handle t = own(H5Tcopy(H5T_C_S1), H5Tclose, w, "cannot create string type");
    check(H5Tset_size(t.get(), variable_length), w, "cannot create string type");
    check(H5Tset_cset(t.get(), H5T_CSET_UTF8), w, "cannot create string type");
    return t;
}

Handle link_create_plist(const Where& w) {
    Handle p = own(H5Pcreate(H5P_LINK_CREATE), H5Pclose, w, "cannot create property list");
    check(H5Pset_create_intermediate_group(p.get(), 1), w, "cannot create property list");
    return p;
}

Handle simple_space(const std::vector<hsize_t>& dims, const Where& w, const std::vector<hsize_t>* maxdims = nullptr) {
    return own(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims ? maxdims->data() : nullptr),
               H5Sclose, w, "cannot create dataspace");
}

std::vector<hsize_t> dims_of(hid_t space, const Where& w) {
    const int rank = check_id(H5Sget_simple_extent_ndims(space), w, "cannot read shape");
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
    if (rank > 0) check_id(H5Sget_simple_extent_dims(space, dims.data(), nullptr), w, "cannot read shape");
    return dims;
}

std::size_t points_of(hid_t space, const Where& w) {
    const hssize_t n = H5Sget_simple_extent_npoints(space);
    if (n < 0) fail(w.file, w.object, "cannot read size");
    return static_cast<std::size_t>(n);
}

H5T_class_t class_of(hid_t type, const Where& w) {
    const H5T_class_t c = H5Tget_class(type);
    if (c == H5T_NO_CLASS) fail(w.file, w.object, "cannot read type");
    return c;
}

// The object headers on the way to `path` (io/hdf5_raw), before HDF5 reads them.
void check_headers(hid_t loc, const std::string& path, const Where& w) {
    const raw::Check c = raw::check_link(loc, path, w.file);
    if (!c.damage.empty()) fail(w.file, w.object, c.damage);
}

Handle open_dataset(hid_t loc, const std::string& name, const Where& w) {
    check_headers(loc, name, w);
    return own(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, w, "cannot open dataset");
}

// What a dataset or attribute may claim, in bytes: no more than the file could
// hold (64 times its size, room for compression), so a damaged dataspace is an
// error, not an allocation of its claim.
void check_claim(double bytes, const Where& w) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(w.file, ec);
    const double limit = 64.0 * static_cast<double>(ec ? 0 : size) + double(1 << 20);
    if (bytes > limit)
        fail(w.file, w.object, fmt::format("claims {:.3g} bytes, more than a file of {} bytes can hold (damaged?)",
                                           bytes, ec ? 0 : size));
}

// Attributes: `object` is "." for the group itself or a member's relative name.
// The object's attribute messages are checked in the file first (io/hdf5_raw):
// HDF5 1.10 reads past its buffers decoding a damaged one, and allocates what
// a variable-length value's damaged length claims.
Handle open_attr(hid_t loc, const std::string& object, const std::string& name, const Where& w) {
    const raw::Check c = raw::check_attribute(loc, object, name, w.file);
    if (!c.damage.empty()) fail(w.file, w.object, c.damage);
    if (c.length) check_claim(static_cast<double>(*c.length), w);
    return own(H5Aopen_by_name(loc, object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, w,
               "cannot open attribute");
}

void write_attr(hid_t loc, const std::string& object, const std::string& name, hid_t file_type, hid_t mem_type,
                hid_t space, const void* data, const Where& w) {
    const htri_t there = H5Aexists_by_name(loc, object.c_str(), name.c_str(), H5P_DEFAULT);
    check(there, w, "cannot query attribute");
    if (there > 0) check(H5Adelete_by_name(loc, object.c_str(), name.c_str(), H5P_DEFAULT), w, "cannot replace attribute");
    const Handle a = own(H5Acreate_by_name(loc, object.c_str(), name.c_str(), file_type, space, H5P_DEFAULT,
                                           H5P_DEFAULT, H5P_DEFAULT),
                         H5Aclose, w, "cannot create attribute");
    check(H5Awrite(a.get(), mem_type, data), w, "cannot write attribute");
}

void write_string_attr(hid_t loc, const std::string& object, const std::string& name, const std::string& value,
                       const Where& w) {
    const Handle t = vlen_utf8_type(w);
    const Handle s = own(H5Screate(H5S_SCALAR), H5Sclose, w, "cannot create dataspace");
    const char* p = value.c_str();
    write_attr(loc, object, name, t.get(), t.get(), s.get(), &p, w);
}

// A variable-length string dataset's type and raw data in the file (io/hdf5_raw),
// checked before HDF5's read, which converts through a buffer as large as a
// damaged length and type claim and copies whatever its heap object claims.
void check_vlen_dataset(hid_t dataset, const Where& w) {
    const raw::Check c = raw::check_vlen_dataset(dataset, w.file);
    if (!c.damage.empty()) fail(w.file, w.object, c.damage);
    if (c.length) check_claim(static_cast<double>(*c.length), w);
}

// HDF5 1.10.8 copies a compact dataset's values out of its layout message
// without checking the message's size against the dataspace: one holding
// fewer bytes (none: a null buffer) crashed H5D__select_read (the run-file
// fuzzer, 2026-12-18). A contiguous dataset's storage HDF5 checks itself.
void check_compact_size(hid_t dataset, std::size_t points, std::size_t bytes_each, const Where& w) {
    const Handle plist = own(H5Dget_create_plist(dataset), H5Pclose, w, "cannot read layout");
    if (H5Pget_layout(plist.get()) != H5D_COMPACT) return;
    const hsize_t held = H5Dget_storage_size(dataset);
    if (static_cast<double>(held) < static_cast<double>(points) * static_cast<double>(bytes_each))
        fail(w.file, w.object,
             fmt::format("is damaged: its compact storage holds {} bytes, less than its {} values of {} bytes", held,
                         points, bytes_each));
}

// Reads a scalar string from an attribute (is_attr) or a dataset, whether it
// was written variable-length (ours, h5py's default) or fixed-length.
std::string read_string_from(hid_t obj, bool is_attr, const Where& w) {
    const Handle ft = own(is_attr ? H5Aget_type(obj) : H5Dget_type(obj), H5Tclose, w, "cannot read type");
    if (class_of(ft.get(), w) != H5T_STRING) fail(w.file, w.object, "is not a string");
    const Handle space = own(is_attr ? H5Aget_space(obj) : H5Dget_space(obj), H5Sclose, w, "cannot read shape");
    if (points_of(space.get(), w) != 1) fail(w.file, w.object, "is not a scalar string");
    const htri_t vlen = H5Tis_variable_str(ft.get());
    check(vlen, w, "cannot read type");
    if (vlen > 0) {
        if (!is_attr) check_vlen_dataset(obj, w);  // an attribute's was checked by open_attr
        const Handle mt = vlen_utf8_type(w);
        char* p = nullptr;
        check(is_attr ? H5Aread(obj, mt.get(), &p) : H5Dread(obj, mt.get(), all, all, H5P_DEFAULT, &p), w,
              "cannot read string");
        std::string out = p ? p : "";
        H5Dvlen_reclaim(mt.get(), space.get(), H5P_DEFAULT, &p);
        return out;
    }
    const std::size_t size = H5Tget_size(ft.get());
    check_claim(static_cast<double>(size), w);
    if (!is_attr) check_compact_size(obj, 1, size, w);
    std::string out(size, '\0');
    check(is_attr ? H5Aread(obj, ft.get(), out.data()) : H5Dread(obj, ft.get(), all, all, H5P_DEFAULT, out.data()),
          w, "cannot read string");
    out.resize(out.find('\0') == std::string::npos ? size : out.find('\0'));
    return out;
}

// The bits of a stored number must lie inside its bytes: HDF5 1.10.8
// converts by the type's precision and offset without checking them against
// its size, and a damaged type (an 8-byte integer of 65535 bits at offset
// 65535: the run-file fuzzer, 2026-12-18) makes H5T__bit_find read far past
// the buffer. A float's sign, exponent and mantissa must lie inside its
// precision.
void check_number_bits(hid_t type, H5T_class_t c, std::size_t bytes, const Where& w) {
    const std::size_t precision = H5Tget_precision(type);
    const int offset = H5Tget_offset(type);
    if (precision == 0 || offset < 0 || static_cast<std::size_t>(offset) + precision > 8 * bytes)
        fail(w.file, w.object,
             fmt::format("has {}-byte numbers of {} bits at bit {} (damaged?)", bytes, precision, offset));
    if (c != H5T_FLOAT) return;
    std::size_t spos = 0, epos = 0, esize = 0, mpos = 0, msize = 0;
    if (H5Tget_fields(type, &spos, &epos, &esize, &mpos, &msize) < 0 || esize == 0 || msize == 0 ||
        spos >= precision || epos + esize > precision || mpos + msize > precision)
        fail(w.file, w.object,
             fmt::format("has floating-point numbers whose sign, exponent or mantissa bits lie outside their {} "
                         "bits (damaged?)",
                         precision));
}

// Numeric read of a whole attribute (is_attr) or dataset into T, converting
// from the stored type; integers only when `need_integer`.
template <class T>
std::vector<T> read_numbers(hid_t obj, bool is_attr, hid_t mem_type, bool need_integer, const Where& w) {
    const Handle ft = own(is_attr ? H5Aget_type(obj) : H5Dget_type(obj), H5Tclose, w, "cannot read type");
    const H5T_class_t c = class_of(ft.get(), w);
    if (c != H5T_INTEGER && (need_integer || c != H5T_FLOAT))
        fail(w.file, w.object, need_integer ? "is not an integer array" : "is not a numeric array");
    const Handle space = own(is_attr ? H5Aget_space(obj) : H5Dget_space(obj), H5Sclose, w, "cannot read shape");
    const std::size_t points = points_of(space.get(), w);
    // HDF5 converts through a buffer sized by the stored element, which a
    // damaged type can make gigabytes: no integer or float is over 16 bytes.
    const std::size_t stored = H5Tget_size(ft.get());
    if (stored == 0 || stored > 16)
        fail(w.file, w.object, fmt::format("has {}-byte numbers (damaged?)", stored));
    check_number_bits(ft.get(), c, stored, w);
    if (!is_attr) check_compact_size(obj, points, stored, w);
    check_claim(static_cast<double>(points) * static_cast<double>(std::max(sizeof(T), stored)), w);
    std::vector<T> out(points);
    if (out.empty()) return out;
    check(is_attr ? H5Aread(obj, mem_type, out.data()) : H5Dread(obj, mem_type, all, all, H5P_DEFAULT, out.data()),
          w, "cannot read");
    return out;
}

// Scalar (no count) or 1-D numeric attribute of the group `loc` itself.
void write_number_attr(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type, const void* data,
                       std::optional<std::size_t> count, const Where& w) {
    const Handle s = count ? simple_space({to_hsize(*count)}, w)
                           : own(H5Screate(H5S_SCALAR), H5Sclose, w, "cannot create dataspace");
    write_attr(loc, ".", name, file_type, mem_type, s.get(), data, w);
}

template <class T>
std::vector<T> read_attr_numbers(hid_t loc, const std::string& name, hid_t mem_type, bool need_integer,
                                 const Where& w) {
    const Handle a = open_attr(loc, ".", name, w);
    return read_numbers<T>(a.get(), true, mem_type, need_integer, w);
}

template <class T>
T read_attr_scalar(hid_t loc, const std::string& name, hid_t mem_type, bool need_integer, const Where& w) {
    const auto v = read_attr_numbers<T>(loc, name, mem_type, need_integer, w);
    if (v.size() != 1) fail(w.file, w.object, fmt::format("has {} elements, expected a scalar", v.size()));
    return v.front();
}

void write_array(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type, const void* data,
                 std::size_t size, std::size_t rows, std::size_t cols, const Where& w) {
    if (rows * cols != size)
        fail(w.file, w.object, fmt::format("has {} values, expected rows x cols = {} x {}", size, rows, cols));
    std::vector<hsize_t> dims{to_hsize(rows)};
    if (cols != 1) dims.push_back(to_hsize(cols));
    const Handle space = simple_space(dims, w);
    const Handle lcpl = link_create_plist(w);
    const Handle d = own(H5Dcreate2(loc, name.c_str(), file_type, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                         H5Dclose, w, "cannot create dataset");
    // An empty vector's data() may be null, which H5Dwrite rejects.
    if (size > 0) check(H5Dwrite(d.get(), mem_type, all, all, H5P_DEFAULT, data), w, "cannot write dataset");
}

}  // namespace

// ---- Handle -----------------------------------------------------------------

struct Handle::Owned {
    Owned(std::int64_t i, Closer c) : id(i), closer(c) {}
    ~Owned() {
        if (id >= 0) closer(id);
    }
    Owned(const Owned&) = delete;
    Owned& operator=(const Owned&) = delete;
    std::int64_t id;
    Closer closer;
};

Handle::Handle(std::int64_t id, Closer closer) {
    try {
        id_ = std::make_shared<Owned>(id, closer);
    } catch (...) {
        closer(id);
        throw;
    }
}

std::int64_t Handle::get() const { return id_ ? id_->id : H5I_INVALID_HID; }
Handle::operator bool() const { return id_ != nullptr && id_->id >= 0; }
std::int64_t Handle::release() {
    if (!id_) return H5I_INVALID_HID;
    const std::int64_t id = id_->id;
    id_->id = H5I_INVALID_HID;
    id_.reset();
    return id;
}

// ---- Group ------------------------------------------------------------------

Group::Group(Handle h, std::filesystem::path file, std::string path)
    : h_(std::move(h)), file_(std::move(file)), path_(std::move(path)) {}

std::string Group::child(const std::string& name) const {
    if (name == ".") return path_;
    return path_ == "/" ? "/" + name : path_ + "/" + name;
}

Group Group::create_group(const std::string& name) const {
    const Where w{file_, child(name)};
    const Handle lcpl = link_create_plist(w);
    Handle g = own(H5Gcreate2(id(), name.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose, w,
                   "cannot create group");
    return {std::move(g), file_, w.object};
}

Group Group::open_group(const std::string& name) const {
    const Where w{file_, child(name)};
    check_headers(id(), name, w);
    Handle g = own(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), H5Gclose, w, "cannot open group");
    return {std::move(g), file_, w.object};
}

bool Group::exists(const std::string& name) const {
    // H5Lexists fails (rather than answering false) when an intermediate link
    // is missing, so test each prefix in turn.
    const Where w{file_, child(name)};
    std::size_t pos = 0;
    while (true) {
        const std::size_t slash = name.find('/', pos);
        const std::string prefix = name.substr(0, slash);
        const htri_t there = H5Lexists(id(), prefix.c_str(), H5P_DEFAULT);
        check(there, w, "cannot query link");
        if (there == 0) return false;
        if (slash == std::string::npos) return true;
        check_headers(id(), prefix, w);  // H5Lexists traverses it next
        pos = slash + 1;
    }
}

std::vector<std::string> Group::members() const {
    std::vector<std::string> out;
    auto collect = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
    };
    hsize_t at = 0;
    check(H5Literate(id(), H5_INDEX_NAME, H5_ITER_INC, &at, collect, &out), {file_, path_},
          "cannot list members");
    return out;
}

void Group::remove(const std::string& name) const {
    check(H5Ldelete(id(), name.c_str(), H5P_DEFAULT), {file_, child(name)}, "cannot remove");
}

void Group::set_attr(const std::string& name, const std::string& value) const {
    write_string_attr(id(), ".", name, value, {file_, path_ + "@" + name});
}

void Group::set_attr(const std::string& name, double value) const {
    write_number_attr(id(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, {}, {file_, path_ + "@" + name});
}

void Group::set_attr(const std::string& name, std::int64_t value) const {
    write_number_attr(id(), name, H5T_STD_I64LE, H5T_NATIVE_INT64, &value, {}, {file_, path_ + "@" + name});
}

void Group::set_attr(const std::string& name, const std::vector<double>& values) const {
    write_number_attr(id(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), values.size(),
                      {file_, path_ + "@" + name});
}

void Group::set_attr(const std::string& name, const std::vector<std::uint8_t>& values) const {
    write_number_attr(id(), name, H5T_STD_U8LE, H5T_NATIVE_UINT8, values.data(), values.size(),
                      {file_, path_ + "@" + name});
}

std::string Group::attr_string(const std::string& name) const { return attr_string_of(".", name); }

double Group::attr_double(const std::string& name) const {
    return read_attr_scalar<double>(id(), name, H5T_NATIVE_DOUBLE, false, {file_, path_ + "@" + name});
}

std::int64_t Group::attr_int(const std::string& name) const {
    return read_attr_scalar<std::int64_t>(id(), name, H5T_NATIVE_INT64, true, {file_, path_ + "@" + name});
}

std::vector<double> Group::attr_doubles(const std::string& name) const {
    return read_attr_numbers<double>(id(), name, H5T_NATIVE_DOUBLE, false, {file_, path_ + "@" + name});
}

std::vector<std::int64_t> Group::attr_ints(const std::string& name) const {
    return read_attr_numbers<std::int64_t>(id(), name, H5T_NATIVE_INT64, true, {file_, path_ + "@" + name});
}

void Group::set_attr_of(const std::string& object, const std::string& name, const std::string& value) const {
    write_string_attr(id(), object, name, value, {file_, child(object) + "@" + name});
}

std::string Group::attr_string_of(const std::string& object, const std::string& name) const {
    const Where w{file_, child(object) + "@" + name};
    const Handle a = open_attr(id(), object, name, w);
    return read_string_from(a.get(), true, w);
}

void Group::write_string(const std::string& name, const std::string& text) const {
    const Where w{file_, child(name)};
    const Handle t = vlen_utf8_type(w);
    const Handle s = own(H5Screate(H5S_SCALAR), H5Sclose, w, "cannot create dataspace");
    const Handle lcpl = link_create_plist(w);
    const Handle d = own(H5Dcreate2(id(), name.c_str(), t.get(), s.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                         H5Dclose, w, "cannot create dataset");
    const char* p = text.c_str();
    check(H5Dwrite(d.get(), t.get(), all, all, H5P_DEFAULT, &p), w, "cannot write dataset");
}

std::string Group::read_string(const std::string& name) const {
    const Where w{file_, child(name)};
    const Handle d = open_dataset(id(), name, w);
    return read_string_from(d.get(), false, w);
}

void Group::write(const std::string& name, const std::vector<double>& data, std::size_t rows, std::size_t cols) const {
    write_array(id(), name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, data.data(), data.size(), rows, cols,
                {file_, child(name)});
}

void Group::write(const std::string& name, const std::vector<std::int64_t>& data, std::size_t rows,
                  std::size_t cols) const {
    write_array(id(), name, H5T_STD_I64LE, H5T_NATIVE_INT64, data.data(), data.size(), rows, cols,
                {file_, child(name)});
}

void Group::write(const std::string& name, const std::vector<std::uint8_t>& data) const {
    write_array(id(), name, H5T_STD_U8LE, H5T_NATIVE_UINT8, data.data(), data.size(), data.size(), 1,
                {file_, child(name)});
}

std::vector<double> Group::read_doubles(const std::string& name) const {
    const Where w{file_, child(name)};
    const Handle d = open_dataset(id(), name, w);
    return read_numbers<double>(d.get(), false, H5T_NATIVE_DOUBLE, false, w);
}

std::vector<std::int64_t> Group::read_ints(const std::string& name) const {
    const Where w{file_, child(name)};
    const Handle d = open_dataset(id(), name, w);
    return read_numbers<std::int64_t>(d.get(), false, H5T_NATIVE_INT64, true, w);
}

std::vector<std::size_t> Group::shape(const std::string& name) const {
    const Where w{file_, child(name)};
    const Handle d = open_dataset(id(), name, w);
    const Handle space = own(H5Dget_space(d.get()), H5Sclose, w, "cannot read shape");
    std::vector<std::size_t> out;
    for (const hsize_t n : dims_of(space.get(), w)) out.push_back(static_cast<std::size_t>(n));
    return out;
}

void Group::create_column(const std::string& name, std::size_t chunk) const {
    const Where w{file_, child(name)};
    if (chunk == 0) fail(file_, w.object, "column chunk size must be positive");
    const std::vector<hsize_t> maxdims{H5S_UNLIMITED};
    const Handle space = simple_space({0}, w, &maxdims);
    const Handle dcpl = own(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, w, "cannot create property list");
    const hsize_t chunk_dims[1] = {to_hsize(chunk)};
    check(H5Pset_chunk(dcpl.get(), 1, chunk_dims), w, "cannot set chunking");
    const Handle lcpl = link_create_plist(w);
    const Handle d = own(H5Dcreate2(id(), name.c_str(), H5T_IEEE_F64LE, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
                         H5Dclose, w, "cannot create column");
}

void Group::append(const std::string& name, const std::vector<double>& values) const {
    if (values.empty()) return;
    const Where w{file_, child(name)};
    const Handle d = open_dataset(id(), name, w);
    const Handle old_space = own(H5Dget_space(d.get()), H5Sclose, w, "cannot read shape");
    const std::vector<hsize_t> dims = dims_of(old_space.get(), w);
    if (dims.size() != 1) fail(file_, w.object, "is not a 1-D column");
    const hsize_t start[1] = {dims[0]};
    const hsize_t count[1] = {to_hsize(values.size())};
    const hsize_t grown[1] = {dims[0] + count[0]};
    check(H5Dset_extent(d.get(), grown), w, "cannot extend column");
    const Handle file_space = own(H5Dget_space(d.get()), H5Sclose, w, "cannot read shape");
    check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr), w,
          "cannot select rows");
    const Handle mem_space = simple_space({count[0]}, w);
    check(H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT, values.data()), w,
          "cannot append to column");
}

// ---- File -------------------------------------------------------------------

File::File(const std::filesystem::path& path, Mode mode) : path_(path) {
    quiet_errors();
    const Where w{path_, ""};
    if (mode == Mode::create_truncate) {
        ::close(create_new_file(path));  // a regular file of ours: never through a planted link (io/safe_file.hpp)
        h_ = own(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), close_file, w, "cannot create file");
    } else {
        std::error_code ec;
        if (!std::filesystem::exists(path, ec)) throw InputError(fmt::format("{}: no such file", path.string()));
        (void)checked_input_size(path, UINTMAX_MAX, "the HDF5 file");  // not a FIFO or a device
        // H5Fopen(RDWR) on an empty file quietly turns it into a new HDF5 file;
        // checking the signature first refuses that and garbage alike.
        if (H5Fis_hdf5(path.c_str()) <= 0) fail(path_, "", "not a readable HDF5 file");
        if (const raw::Check c = raw::check_root(path); !c.damage.empty()) fail(path_, "/", c.damage);
        const hid_t id = H5Fopen(path.c_str(), mode == Mode::read_only ? H5F_ACC_RDONLY : H5F_ACC_RDWR, H5P_DEFAULT);
        if (id < 0) fail(path_, "", "not a readable HDF5 file");
        h_ = Handle(id, close_file);
    }
    root_ = Group(own(H5Gopen2(h_.get(), "/", H5P_DEFAULT), H5Gclose, {path_, "/"}, "cannot open root group"), path_, "/");
}

void File::flush() const { check(H5Fflush(h_.get(), H5F_SCOPE_GLOBAL), {path_, ""}, "cannot flush file"); }

void File::close() {
    if (!h_) return;
    root_ = Group();
    const hid_t id = h_.release();
    const herr_t flushed = H5Fflush(id, H5F_SCOPE_GLOBAL);
    std::string why = flushed < 0 ? stack_message() : std::string();
    const herr_t closed = close_file(id);
    if (closed < 0 && why.empty()) why = stack_message();
    if (flushed < 0 || closed < 0) {
        a_close_failed = true;
        throw InputError(fmt::format("{}: cannot write the file to disk{}{}", path_.string(), system_reason(why),
                                     why.empty() ? "" : " (HDF5: " + why + ")"));
    }
}

}  // namespace shearcell::h5
