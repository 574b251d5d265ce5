#pragma once
// One HDF5 file per run, DIR/run.h5, layout documented in notes/output-format.md.
// The file is written as DIR/run.h5.tmp and renamed into place by finish(), so an
// interrupted run never leaves a half-written run.h5. An existing run.h5 is
// never overwritten unless `force` is set. finish() also writes the XDMF 3
// sidecar DIR/run.xdmf (via run.xdmf.tmp + rename) describing the frames, so
// ParaView can open them; no sidecar is written for a run without frames.
#include "shearcell/core/box.hpp"
#include "shearcell/core/grains.hpp"
#include "shearcell/io/hdf5_file.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace shearcell {

struct RunOutputInfo {
    std::string resolved_config;          // TOML text of the fully resolved config
    std::vector<std::string> columns;     // time-series column names, in row order
    std::vector<std::string> units;       // one unit string per column ("J", "s", "1")
};

class RunOutput {
public:
    // Rows are buffered and written (then the file flushed) this often, so a
    // killed run leaves a .tmp that holds all but the last few rows.
    static constexpr std::size_t flush_every_rows = 64;

    // Throws InputError if DIR/run.h5 exists and !force (naming the file and
    // --force), before touching anything; or if the column names/units are bad.
    RunOutput(const std::filesystem::path& dir, const RunOutputInfo& info, bool force);
    // Without finish(): writes buffered rows, sets status "interrupted: ...",
    // closes run.h5.tmp and leaves it for inspection; run.h5 is never touched.
    ~RunOutput();
    RunOutput(const RunOutput&) = delete;
    RunOutput& operator=(const RunOutput&) = delete;

    // One time-series row, values in `columns` order. Throws InputError if the
    // count is wrong or any value is non-finite (no NaN ever reaches a file).
    void append_row(const std::vector<double>& values);

    // A frame under /frames/NAME: grains written in id order. Throws InputError
    // (writing nothing) on a non-finite position or velocity, naming the grain
    // id, or if the frame already exists. Flushes the file.
    void write_frame(const std::string& name, const Grains& grains, const Box& box,
                     std::int64_t step, double time);

    // Records the root attribute `status` ("completed" or "failed: <message>"),
    // closes the file and renames run.h5.tmp -> run.h5. Then, if any frame was
    // written, writes DIR/run.xdmf (through run.xdmf.tmp and a rename; an old
    // run.xdmf is replaced, none is removed). Returns the final run.h5 path.
    // Throws InputError if the sidecar cannot be written (run.h5 is complete).
    std::filesystem::path finish(const std::string& status);

    // The open file's root group, for writers of their own groups and attributes
    // (io/implicit_stats_io.hpp). Throws std::logic_error after finish().
    [[nodiscard]] h5::Group root() const;

    [[nodiscard]] const std::filesystem::path& final_path() const { return final_; }
    [[nodiscard]] const std::filesystem::path& tmp_path() const { return tmp_; }
    [[nodiscard]] const std::filesystem::path& xdmf_path() const { return xdmf_; }

    // What the XDMF sidecar needs to know about one frame written so far.
    struct FrameRecord {
        std::string name;
        std::int64_t step;
        double time;
        std::size_t grains;  // N
    };

private:
    void require_open(const char* what) const;
    void write_pending();
    void write_xdmf() const;

    std::filesystem::path tmp_, final_, xdmf_;
    bool force_;
    std::unique_ptr<h5::File> file_;
    std::vector<std::string> columns_;
    std::vector<std::vector<double>> pending_;  // per column, rows not yet written
    std::size_t rows_ = 0;                      // rows accepted so far (for messages)
    std::vector<FrameRecord> frames_;           // in write order, for the sidecar
    bool finished_ = false;
};

}  // namespace shearcell
