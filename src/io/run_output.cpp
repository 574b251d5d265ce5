#include "shearcell/io/run_output.hpp"

#include "shearcell/core/error.hpp"
#include "shearcell/core/threads.hpp"
#include "shearcell/io/safe_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <unistd.h>
#include <set>
#include <stdexcept>
#include <system_error>

namespace shearcell {

namespace {

constexpr std::int64_t format_version = 1;

#ifdef SHEARCELL_VERSION
constexpr const char* program_version = SHEARCELL_VERSION;
#else
constexpr const char* program_version = "unknown";
#endif

std::string utc_now_iso8601() {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &utc);
    return buf;
}

// A name that becomes one HDF5 link: "a/b" would silently create a group and
// "," would break the comma-joined `columns` attribute.
bool bad_link_name(const std::string& name, bool allow_comma) {
    return name.empty() || name == "." || name.find('/') != std::string::npos ||
           (!allow_comma && name.find(',') != std::string::npos);
}

void validate(const RunOutputInfo& info, const std::filesystem::path& file) {
    if (info.units.size() != info.columns.size())
        throw InputError(fmt::format("{}: {} time-series columns but {} units", file.string(), info.columns.size(),
                                     info.units.size()));
    std::set<std::string> seen;
    for (const auto& c : info.columns) {
        if (bad_link_name(c, false))
            throw InputError(fmt::format("{}: bad time-series column name '{}' (empty, '.', or contains '/' or ',')",
                                         file.string(), c));
        if (!seen.insert(c).second)
            throw InputError(fmt::format("{}: time-series column '{}' appears twice", file.string(), c));
    }
}

// A control character cannot appear in XML 1.0 at all (not even as a
// character reference, except tab, LF and CR), so such a frame name could
// not be described in run.xdmf.
bool has_control_char(const std::string& name) {
    return std::any_of(name.begin(), name.end(), [](char ch) {
        const auto u = static_cast<unsigned char>(ch);
        return u < 0x20 || u == 0x7f;
    });
}

// Text for an XML attribute value or character data.
std::string xml_escape(const std::string& s) {
    std::string out;
    out.reserve(s.size());
    for (const char ch : s) {
        switch (ch) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&apos;"; break;
            default: out += ch;
        }
    }
    return out;
}

// One HDF DataItem pointing into the sidecar's neighbour "run.h5" (relative,
// so the pair can be moved together).
std::string data_item(const std::string& dims, const char* number_type, int precision, const std::string& frame,
                      const std::string& dataset) {
    return fmt::format(
        "          <DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">"
        "run.h5:/frames/{}/{}</DataItem>\n",
        dims, number_type, precision, xml_escape(frame), dataset);
}

bool has_all_grains(const h5::Group& frame) {
    return frame.exists("analysis/all_grains");
}

// The frame's per-grain analysis over all its rows (analysis/all_grains/):
// what a viewer colours or thresholds by.
struct NodeArray {
    const char* name;
    const char* number_type;
    int precision;
};
constexpr NodeArray analysis_node_arrays[] = {
    {"analysed", "UChar", 1}, {"phi_local", "Float", 8},  {"q6", "Float", 8},
    {"crystalline", "UChar", 1}, {"crystallite", "Int", 8}, {"structure", "UChar", 1},
};

std::string xdmf_text(std::vector<RunOutput::FrameRecord> frames) {
    std::stable_sort(frames.begin(), frames.end(),
                     [](const RunOutput::FrameRecord& a, const RunOutput::FrameRecord& b) { return a.step < b.step; });
    // One time step per state: a frame of the same step as an earlier one (the
    // final frame after the last cycle's) is the same state, and a temporal
    // collection with two grids at one time shows the second as empty (ParaView).
    frames.erase(std::unique(frames.begin(), frames.end(),
                             [](const RunOutput::FrameRecord& a, const RunOutput::FrameRecord& b) { return a.step == b.step; }),
                 frames.end());
    std::string out =
        "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
        "<!-- Written by shearcell alongside run.h5; regenerated when a run finishes. -->\n"
        "<Xdmf Version=\"3.0\">\n"
        "  <Domain>\n"
        "    <Grid Name=\"frames\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (const auto& fr : frames) {
        const std::string n = std::to_string(fr.grains);
        const std::string n3 = n + " 3";
        out += fmt::format("      <Grid Name=\"{}\" GridType=\"Uniform\">\n", xml_escape(fr.name));
        out += fmt::format("        <Time Value=\"{}\"/>\n", fr.time);
        out += fmt::format(
            "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\"/>\n", n);
        out += "        <Geometry GeometryType=\"XYZ\">\n";
        out += data_item(n3, "Float", 8, fr.name, "position");
        out += "        </Geometry>\n";
        out += "        <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n";
        out += data_item(n3, "Float", 8, fr.name, "velocity");
        out += "        </Attribute>\n";
        out += "        <Attribute Name=\"role\" AttributeType=\"Scalar\" Center=\"Node\">\n";
        out += data_item(n, "UChar", 1, fr.name, "role");
        out += "        </Attribute>\n";
        out += "        <Attribute Name=\"id\" AttributeType=\"Scalar\" Center=\"Node\">\n";
        out += data_item(n, "Int", 8, fr.name, "id");
        out += "        </Attribute>\n";
        out += "        <Attribute Name=\"type\" AttributeType=\"Scalar\" Center=\"Node\">\n";
        out += data_item(n, "Int", 8, fr.name, "type");
        out += "        </Attribute>\n";
        if (fr.radius) {  // ParaView's Point Gaussian and Glyph scale by it
            out += "        <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n";
            out += data_item(n, "Float", 8, fr.name, "radius");
            out += "        </Attribute>\n";
        }
        if (fr.analysis)
            for (const NodeArray& a : analysis_node_arrays) {
                out += fmt::format("        <Attribute Name=\"{}\" AttributeType=\"Scalar\" Center=\"Node\">\n", a.name);
                out += data_item(n, a.number_type, a.precision, fr.name, fmt::format("analysis/all_grains/{}", a.name));
                out += "        </Attribute>\n";
            }
        out += "      </Grid>\n";
    }
    out +=
        "    </Grid>\n"
        "  </Domain>\n"
        "</Xdmf>\n";
    return out;
}

}  // namespace

RunOutput::RunOutput(const std::filesystem::path& dir, const RunOutputInfo& info, bool force)
    : dir_(dir), tmp_(dir / "run.h5.tmp"), final_(dir / "run.h5"), xdmf_(dir / "run.xdmf"), force_(force),
      diameter_(info.diameter), columns_(info.columns) {
    // Refuse before creating anything, so a refused run leaves no trace.
    std::error_code ec;
    if (std::filesystem::exists(final_, ec) && !force)
        throw InputError(fmt::format("{} exists; use --force to overwrite", final_.string()));
    validate(info, final_);
    std::filesystem::create_directories(dir, ec);
    if (ec) throw InputError(fmt::format("{}: cannot create output directory: {}", dir.string(), ec.message()));

    file_ = std::make_unique<h5::File>(tmp_, h5::File::Mode::create_truncate);
    const h5::Group root = file_->root();
    root.set_attr("format", "shearcell-run");
    root.set_attr("format_version", format_version);
    root.set_attr("program_version", program_version);
    root.set_attr("created", utc_now_iso8601());
    // Overwritten by finish() or the destructor; still "running" in the .tmp
    // of a killed process.
    root.set_attr("status", "running");
    // The threads of the contact-force pass (core/threads.hpp): a fact of the
    // run, not of its results, so not in the config.
    root.set_attr("threads", default_threads());
    // 1: each step pass ran on all of them or on one, as its timings chose
    // (core/pass_threads.hpp); 0: --fixed-threads.
    root.set_attr("threads_adaptive", adaptive_threads() ? 1 : 0);
    root.write_string("config", info.resolved_config);

    const h5::Group ts = root.create_group("timeseries");
    std::string joined;
    for (std::size_t k = 0; k < columns_.size(); ++k) {
        ts.create_column(columns_[k]);
        ts.set_attr_of(columns_[k], "unit", info.units[k]);
        joined += (k ? "," : "") + columns_[k];
    }
    ts.set_attr("columns", joined);
    (void)root.create_group("frames");
    pending_.assign(columns_.size(), {});
    file_->flush();
}

namespace {

// The first line where two texts differ, for a refused resume.
std::string first_difference(const std::string& a, const std::string& b) {
    std::size_t pa = 0, pb = 0;
    while (pa < a.size() || pb < b.size()) {
        const std::size_t ea = std::min(a.find('\n', pa), a.size()), eb = std::min(b.find('\n', pb), b.size());
        const std::string la = a.substr(pa, ea - pa), lb = b.substr(pb, eb - pb);
        if (la != lb) return fmt::format("checkpoint has '{}', this config '{}'", la, lb);
        pa = ea + 1;
        pb = eb + 1;
    }
    return "they differ";
}

}  // namespace

RunOutput::RunOutput(const std::filesystem::path& dir, const RunOutputInfo& info, const ResumeFrom& from)
    : dir_(dir), tmp_(dir / "run.h5.tmp"), final_(dir / "run.h5"), xdmf_(dir / "run.xdmf"), force_(false),
      diameter_(info.diameter), columns_(info.columns) {
    std::error_code ec;
    if (std::filesystem::exists(final_, ec))
        throw InputError(fmt::format("{} exists: that run completed, there is nothing to resume", final_.string()));
    validate(info, final_);
    {
        const h5::File ck(from.checkpoint, h5::File::Mode::read_only);
        const h5::Group root = ck.root();
        const std::string stored = root.read_string("config");
        if (stored != info.resolved_config)
            throw InputError(fmt::format("{}: the checkpoint was written with another config ({}); resume with the "
                                         "config that started the run",
                                         from.checkpoint.string(), first_difference(stored, info.resolved_config)));
        std::string joined;
        for (std::size_t k = 0; k < columns_.size(); ++k) joined += (k ? "," : "") + columns_[k];
        if (root.open_group("timeseries").attr_string("columns") != joined)
            throw InputError(fmt::format("{}: the checkpoint's time-series columns differ from this build's",
                                         from.checkpoint.string()));
    }
    ::close(create_new_file(tmp_));  // our own regular file: the copy does not follow a planted link
    std::filesystem::copy_file(from.checkpoint, tmp_, std::filesystem::copy_options::overwrite_existing, ec);
    if (ec)
        throw InputError(fmt::format("cannot copy {} to {}: {}", from.checkpoint.string(), tmp_.string(),
                                     ec.message()));
    file_ = std::make_unique<h5::File>(tmp_, h5::File::Mode::read_write);
    const h5::Group root = file_->root();
    root.remove("checkpoint");
    root.set_attr("status", "running");
    root.set_attr("resumed_from", from.checkpoint.filename().string());
    root.set_attr("threads", default_threads());  // this part's
    root.set_attr("threads_adaptive", adaptive_threads() ? 1 : 0);
    rows_ = root.open_group("timeseries").shape(columns_.front()).front();
    const h5::Group frames = root.open_group("frames");
    for (const std::string& name : frames.members()) {
        const h5::Group fr = frames.open_group(name);
        frames_.push_back({name, fr.attr_int("step"), fr.attr_double("time"), fr.shape("id").front(),
                           fr.exists("radius"), has_all_grains(fr)});
    }
    pending_.assign(columns_.size(), {});
    file_->flush();
}

void RunOutput::checkpoint(const std::function<void(const h5::Group&)>& write_state) {
    require_open("checkpoint");
    write_pending();
    file_->flush();
    const std::filesystem::path target = dir_ / "checkpoint.h5", prev = dir_ / "checkpoint.prev.h5";
    std::filesystem::path tmp = target;
    tmp += ".tmp";
    std::error_code ec;
    ::close(create_new_file(tmp));  // a regular file of ours: the copy does not follow a planted link
    std::filesystem::copy_file(tmp_, tmp, std::filesystem::copy_options::overwrite_existing, ec);
    if (ec) throw InputError(fmt::format("cannot copy {} to {}: {}", tmp_.string(), tmp.string(), ec.message()));
    {
        h5::File ck(tmp, h5::File::Mode::read_write);
        ck.root().set_attr("status", "checkpoint");
        write_state(ck.root());
        ck.close();  // checked: a full disk stops here, and checkpoint.h5 stays as it was
    }
    sync_file(tmp);
    if (std::filesystem::exists(target, ec)) {
        std::filesystem::rename(target, prev, ec);
        if (ec) throw InputError(fmt::format("cannot rename {} to {}: {}", target.string(), prev.string(), ec.message()));
    }
    std::filesystem::rename(tmp, target, ec);
    if (ec) throw InputError(fmt::format("cannot rename {} to {}: {}", tmp.string(), target.string(), ec.message()));
    sync_dir(dir_);
}

void RunOutput::suspend(const std::string& status) {
    require_open("suspend");
    finished_ = true;
    write_pending();
    file_->root().set_attr("status", status);
    file_->close();
    file_.reset();
}

RunOutput::~RunOutput() {
    if (finished_ || !file_) return;
    // Best effort only: we may be unwinding from an HDF5 failure (disk full),
    // and a destructor must not throw.
    try {
        write_pending();
        file_->root().set_attr("status", "interrupted: RunOutput destroyed before finish()");
        file_->flush();
    } catch (...) {
    }
    file_.reset();
}

void RunOutput::require_open(const char* what) const {
    if (finished_ || !file_) throw std::logic_error(fmt::format("RunOutput::{} after finish()", what));
}

void RunOutput::write_pending() {
    if (pending_.empty() || pending_.front().empty()) return;
    const h5::Group ts = file_->root().open_group("timeseries");
    for (std::size_t k = 0; k < columns_.size(); ++k) {
        ts.append(columns_[k], pending_[k]);
        pending_[k].clear();
    }
}

void RunOutput::append_row(const std::vector<double>& values) {
    require_open("append_row");
    if (values.size() != columns_.size())
        throw InputError(fmt::format("{}: time-series row has {} values, expected {} ({})", tmp_.string(),
                                     values.size(), columns_.size(), fmt::join(columns_, ",")));
    for (std::size_t k = 0; k < values.size(); ++k)
        if (!std::isfinite(values[k]))
            throw InputError(fmt::format("{}: time-series column '{}' is {} (row {})", tmp_.string(), columns_[k],
                                         values[k], rows_));
    for (std::size_t k = 0; k < values.size(); ++k) pending_[k].push_back(values[k]);
    ++rows_;
    if (!pending_.empty() && pending_.front().size() >= flush_every_rows) {
        write_pending();
        file_->flush();
    }
}

void RunOutput::write_frame(const std::string& name, const Grains& grains, const Box& box, std::int64_t step,
                            double time, const std::function<void(const h5::Group&)>& extra) {
    require_open("write_frame");
    if (bad_link_name(name, true))
        throw InputError(fmt::format("{}: bad frame name '{}' (empty, '.', or contains '/')", tmp_.string(), name));
    if (has_control_char(name))
        throw InputError(fmt::format("{}: bad frame name '{}' (contains a control character, which run.xdmf "
                                     "cannot hold)",
                                     tmp_.string(), name));
    const h5::Group frames = file_->root().open_group("frames");
    if (frames.exists(name)) throw InputError(fmt::format("{}: frame '{}' already written", tmp_.string(), name));
    if (!std::isfinite(time))
        throw InputError(fmt::format("{}: frame '{}': time is {}", tmp_.string(), name, time));

    const std::vector<std::size_t> order = grains.id_order();
    const std::size_t n = order.size();
    std::vector<std::int64_t> id(n), type(n), image(3 * n);
    std::vector<std::uint8_t> role(n);
    std::vector<double> x(3 * n), v(3 * n);
    // Gather (and check) everything first, so a refused frame writes nothing.
    for (std::size_t k = 0; k < n; ++k) {
        const auto j = static_cast<Eigen::Index>(order[k]);
        id[k] = grains.id[order[k]];
        type[k] = grains.type[order[k]];
        role[k] = static_cast<std::uint8_t>(grains.role[order[k]]);
        for (Eigen::Index c = 0; c < 3; ++c) {
            const std::size_t at = 3 * k + static_cast<std::size_t>(c);
            x[at] = grains.x(c, j);
            v[at] = grains.v(c, j);
            image[at] = grains.image(c, j);
            if (!std::isfinite(x[at]) || !std::isfinite(v[at]))
                throw InputError(fmt::format(
                    "{}: frame '{}' (step {}): grain id {} has non-finite {}: position ({}, {}, {}) m, "
                    "velocity ({}, {}, {}) m/s",
                    tmp_.string(), name, step, id[k], std::isfinite(x[at]) ? "velocity" : "position",
                    grains.x(0, j), grains.x(1, j), grains.x(2, j), grains.v(0, j), grains.v(1, j), grains.v(2, j)));
        }
    }

    write_pending();
    const h5::Group f = frames.create_group(name);
    f.set_attr("step", step);
    f.set_attr("time", time);
    f.set_attr("box_lo", std::vector<double>{box.lo.x(), box.lo.y(), box.lo.z()});
    f.set_attr("box_hi", std::vector<double>{box.hi.x(), box.hi.y(), box.hi.z()});
    f.set_attr("periodic", std::vector<std::uint8_t>{box.periodic[0], box.periodic[1], box.periodic[2]});
    f.write("id", id, n, 1);
    f.write("role", role);
    f.set_attr_of("role", "legend", "0 free, 1 fixed, 2 driven");
    f.write("type", type, n, 1);
    f.write("position", x, n, 3);
    f.set_attr_of("position", "unit", "m");
    f.write("velocity", v, n, 3);
    f.set_attr_of("velocity", "unit", "m/s");
    f.write("image", image, n, 3);
    if (diameter_ > 0.0) {
        f.write("radius", std::vector<double>(n, 0.5 * diameter_), n, 1);
        f.set_attr_of("radius", "unit", "m");
    }
    if (extra) extra(f);
    file_->flush();
    frames_.push_back({name, step, time, n, diameter_ > 0.0, has_all_grains(f)});
}

std::filesystem::path RunOutput::finish(const std::string& status) {
    require_open("finish");
    finished_ = true;  // whatever happens below, the destructor must not touch the file again
    write_pending();
    file_->root().set_attr("status", status);
    file_->close();  // checked: on a full disk this throws, naming run.h5.tmp, and run.h5 is not replaced
    file_.reset();
    std::error_code ec;
    // A run.h5 may have appeared while we ran (another process); keep the promise.
    if (!force_ && std::filesystem::exists(final_, ec))
        throw InputError(fmt::format("{} exists; use --force to overwrite (this run is in {})", final_.string(),
                                     tmp_.string()));
    // The sidecar first (it names run.h5, which follows): a kill between the
    // two renames leaves run.h5.tmp and the checkpoints, so --resume finishes
    // the run. A run without frames (one that failed early) gets no sidecar;
    // an old run.xdmf is left alone rather than deleted.
    std::string sidecar_error;
    try {
        if (!frames_.empty()) write_xdmf();
    } catch (const InputError& e) {
        sidecar_error = e.what();
    }
    publish(tmp_, final_);
    if (!sidecar_error.empty()) throw InputError(fmt::format("{} ({} is complete)", sidecar_error, final_.string()));
    return final_;
}

void RunOutput::write_xdmf() const {
    std::filesystem::path tmp = xdmf_;
    tmp += ".tmp";
    const std::string text = xdmf_text(frames_);
    const int fd = create_new_file(tmp);
    const bool written = write_all(fd, text.data(), text.size());
    const int e = written ? 0 : errno;
    if (::close(fd) != 0 || !written) {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw InputError(fmt::format("{}: cannot write the XDMF sidecar: {}", tmp.string(), std::strerror(e ? e : errno)));
    }
    try {
        publish(tmp, xdmf_);
    } catch (...) {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw;
    }
}

h5::Group RunOutput::root() const {
    require_open("root");
    return file_->root();
}

}  // namespace shearcell
