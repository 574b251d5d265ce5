#include "shearcell/io/text_file.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/io/safe_file.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <system_error>

namespace shearcell::textio {

void fail(const std::filesystem::path& file, std::size_t line, std::string_view message) {
    if (line == 0) throw InputError(fmt::format("{}: {}", file.string(), message));
    throw InputError(fmt::format("{}:{}: {}", file.string(), line, message));
}

std::vector<std::string> read_lines(const std::filesystem::path& file) {
    // A FIFO would block and /dev/zero never end: regular files only, of a
    // size a grain file can have (10^7 grains of XYZ are about 1 GB).
    (void)checked_input_size(file, std::uintmax_t{4} << 30, "the input file");
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(fmt::format("cannot open {}: {}", file.string(), std::strerror(errno)));
    std::vector<std::string> lines;
    std::string line;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        lines.push_back(std::move(line));
    }
    if (in.bad()) throw InputError(fmt::format("cannot read {}: {}", file.string(), std::strerror(errno)));
    return lines;
}

std::vector<std::string_view> split_words(std::string_view text) {
    std::vector<std::string_view> words;
    std::size_t pos = 0;
    while (true) {
        pos = text.find_first_not_of(" \t\r\n\v\f", pos);
        if (pos == std::string_view::npos) break;
        const std::size_t end = std::min(text.find_first_of(" \t\r\n\v\f", pos), text.size());
        words.push_back(text.substr(pos, end - pos));
        pos = end;
    }
    return words;
}

namespace {
// from_chars refuses a leading '+', which some writers emit.
std::string_view strip_plus(std::string_view token) {
    if (token.size() > 1 && token.front() == '+' && token[1] != '-' && token[1] != '+')
        token.remove_prefix(1);
    return token;
}
}  // namespace

double parse_double(std::string_view token, const std::filesystem::path& file, std::size_t line,
                    std::string_view what) {
    const std::string_view t = strip_plus(token);
    double value = 0.0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc() || end != t.data() + t.size())
        fail(file, line, fmt::format("expected a number for {}, found '{}'", what, token));
    if (!std::isfinite(value)) fail(file, line, fmt::format("{} is not finite ('{}')", what, token));
    return value;
}

std::int64_t parse_int(std::string_view token, const std::filesystem::path& file, std::size_t line,
                       std::string_view what) {
    const std::string_view t = strip_plus(token);
    std::int64_t value = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc() || end != t.data() + t.size())
        fail(file, line, fmt::format("expected an integer for {}, found '{}'", what, token));
    return value;
}

void place_in_box(Snapshot& snap, const std::filesystem::path& file,
                  const std::vector<std::size_t>& line_of_grain) {
    static constexpr std::array<char, 3> axis_name{'x', 'y', 'z'};
    const Box& box = snap.box;
    Grains& g = snap.grains;
    for (int a = 0; a < 3; ++a) {
        const double lo = box.lo[a], hi = box.hi[a], len = hi - lo;
        const bool periodic = box.periodic[static_cast<std::size_t>(a)];
        for (Eigen::Index k = 0; k < g.cols(); ++k) {
            double& x = g.x(a, k);
            const std::size_t line = line_of_grain[static_cast<std::size_t>(k)];
            if (!periodic) {
                if (x < lo || x > hi)
                    fail(file, line,
                         fmt::format("grain at {} = {} lies outside the box [{}, {}] on the non-periodic {} axis",
                                     axis_name[static_cast<std::size_t>(a)], x, lo, hi,
                                     axis_name[static_cast<std::size_t>(a)]));
                continue;
            }
            if (x >= lo && x < hi) continue;  // leave in-box values bit-for-bit untouched
            const double wraps = std::floor((x - lo) / len);
            if (std::abs(wraps) > 1e6)
                fail(file, line,
                     fmt::format("grain at {} = {} is {} box lengths away from the box",
                                 axis_name[static_cast<std::size_t>(a)], x, wraps));
            auto shift = static_cast<int>(wraps);
            x -= shift * len;
            // Rounding in x - shift * len can land one ulp outside [lo, hi).
            if (x >= hi) { x -= len; ++shift; }
            if (x < lo) { x += len; --shift; }
            g.image(a, k) += shift;
        }
    }
}

void check_finite(const Grains& grains, const Box& box, const std::filesystem::path& file) {
    if (!box.lo.allFinite() || !box.hi.allFinite())
        throw InputError(fmt::format("refusing to write {}: the box is not finite", file.string()));
    const auto refuse = [&](Eigen::Index k, const char* quantity, const Eigen::Matrix3Xd& m) {
        throw InputError(fmt::format("refusing to write {}: grain id {} has a non-finite {} ({}, {}, {})",
                                     file.string(), grains.id[static_cast<std::size_t>(k)], quantity,
                                     m(0, k), m(1, k), m(2, k)));
    };
    for (Eigen::Index k = 0; k < grains.cols(); ++k) {
        if (!grains.x.col(k).allFinite()) refuse(k, "position", grains.x);
        if (!grains.v.col(k).allFinite()) refuse(k, "velocity", grains.v);
    }
}

namespace {
struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};
}  // namespace

void write_atomically(const std::filesystem::path& file, const std::function<void(std::FILE*)>& body) {
    std::filesystem::path tmp = file;
    tmp += ".tmp";
    const int fd = create_new_file(tmp);  // exclusive, never through a planted link
    std::unique_ptr<std::FILE, FileCloser> out(::fdopen(fd, "wb"));
    if (!out) {
        const int e = errno;
        ::close(fd);
        throw InputError(fmt::format("cannot write {}: {}", tmp.string(), std::strerror(e)));
    }
    try {
        try {
            body(out.get());
        } catch (const std::system_error& e) {  // fmt::print on a full disk: "cannot write to file"
            throw InputError(fmt::format("cannot write {}: {}", tmp.string(), e.code().message()));
        }
        // Closed with its status checked; publish() fsyncs it before the rename.
        if (std::fflush(out.get()) != 0 || std::ferror(out.get()) != 0)
            throw InputError(fmt::format("cannot write {}: {}", tmp.string(), std::strerror(errno)));
        if (std::fclose(out.release()) != 0)
            throw InputError(fmt::format("cannot write {}: {}", tmp.string(), std::strerror(errno)));
    } catch (...) {
        out.reset();
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw;
    }
    try {
        publish(tmp, file);
    } catch (...) {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw;
    }
}

}  // namespace shearcell::textio
