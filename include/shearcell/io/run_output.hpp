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
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace shearcell {

struct RunOutputInfo {
    std::string resolved_config;          // TOML text of the fully resolved config
    std::vector<std::string> columns;     // time-series column names, in row order
    std::vector<std::string> units;       // one unit string per column ("J", "s", "1")
    double diameter = 0.0;                // m; > 0: every frame gets a `radius` dataset (d/2 per grain), for viewers

    // The columns and units of an observable table (core/observables.hpp).
    template <class Table>
    void set_columns(const Table& table) {
        columns.clear();
        units.clear();
        for (const auto& c : table) {
            columns.push_back(c.name);
            units.push_back(c.unit);
        }
    }
};

// Where a resumed run's output starts: a checkpoint file (io/checkpoint.hpp),
// itself a copy of the run file as it stood.
struct ResumeFrom {
    std::filesystem::path checkpoint;
};

class RunOutput {
public:
    // Rows are buffered and written (then the file flushed) this often, so a
    // killed run leaves a .tmp that holds all but the last few rows.
    static constexpr std::size_t flush_every_rows = 64;

    // Throws InputError if DIR/run.h5 exists and !force (naming the file and
    // --force), before touching anything; or if the column names/units are bad.
    RunOutput(const std::filesystem::path& dir, const RunOutputInfo& info, bool force);
    // Resumes: DIR/run.h5.tmp becomes a copy of the checkpoint (what the killed
    // run wrote after it is replaced; it is repeated identically), without its
    // /checkpoint group. Throws InputError, touching nothing, if DIR/run.h5
    // exists (the run completed), or if the checkpoint's resolved config or
    // columns differ from `info`'s (naming the first differing line).
    RunOutput(const std::filesystem::path& dir, const RunOutputInfo& info, const ResumeFrom& from);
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
    // `extra`, if given, writes more into the frame's group (the analysis).
    void write_frame(const std::string& name, const Grains& grains, const Box& box,
                     std::int64_t step, double time, const std::function<void(const h5::Group&)>& extra = {});

    // Writes DIR/checkpoint.h5: the rows and frames so far plus a /checkpoint
    // group filled by `write_state`, through checkpoint.h5.tmp (fsync'ed) and
    // renames; the previous checkpoint is kept as checkpoint.prev.h5.
    void checkpoint(const std::function<void(const h5::Group&)>& write_state);

    // Stops without finishing: rows written, status `status` (e.g. "halted at
    // cycle 10; resume with --resume DIR"), run.h5.tmp closed and left for a
    // resume. run.h5 is not written.
    void suspend(const std::string& status);

    // Time-series rows accepted so far (a resumed run counts the checkpoint's).
    [[nodiscard]] std::size_t rows() const { return rows_; }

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
        bool radius = false; // the frame has a `radius` dataset
        bool analysis = false;  // the frame has `analysis/all_grains/` (io/analysis_io.hpp)
    };

private:
    void require_open(const char* what) const;
    void write_pending();
    void write_xdmf() const;

    std::filesystem::path dir_, tmp_, final_, xdmf_;
    bool force_;
    double diameter_ = 0.0;
    std::unique_ptr<h5::File> file_;
    std::vector<std::string> columns_;
    std::vector<std::vector<double>> pending_;  // per column, rows not yet written
    std::size_t rows_ = 0;                      // rows accepted so far (for messages)
    std::vector<FrameRecord> frames_;           // in write order, for the sidecar
    bool finished_ = false;
};

}  // namespace shearcell
