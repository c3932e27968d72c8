// OUTDIR/checkpoint.json: what `matfit fit --resume OUTDIR` continues from. Written atomically
// (temporary file, then rename) at the start of a fit and after every generation of the GA: the
// command line the fit was started with, the GA's state and the trace so far. Numbers are
// written as C99 hexadecimal floats, so a resumed run sees bit-identical values.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "matfit/optim/ga.h"
#include "matfit/optim/trace.h"

namespace matfit::app {

struct Checkpoint {
    std::vector<std::string> args;          // the fit's arguments after "fit", without -o and --force
    std::string cwd;                        // the folder they were given in (relative paths)
    std::optional<optim::GaState> ga;       // absent before the first generation, or for other methods
    std::vector<optim::TracedObjective::Entry> trace;  // improvements so far
    std::size_t trace_evaluations = 0;
    double trace_seconds = 0;
    bool finished = false;                  // the fit completed and wrote its results
};

inline constexpr const char* kCheckpointFile = "checkpoint.json";

void write_checkpoint(const std::string& outdir, const Checkpoint& c);
// InputError naming the file when it is missing, not JSON or not a checkpoint of this version.
Checkpoint read_checkpoint(const std::string& outdir);

// The settings to keep in a checkpoint: argv after the command without -o/--outdir, --force,
// --resume, --threads, --plot and -q (which change where and how, not what is computed).
std::vector<std::string> resumable_args(int argc, char** argv);

// `matfit fit --resume OUTDIR [-q]`: the command line to run instead (the checkpoint's arguments,
// -o OUTDIR made absolute), after changing to the folder they were given in; empty when argv is
// not a resume. Prints and exits 0 for a fit that already finished. InputError for anything else
// next to --resume, or a checkpoint that cannot be read.
std::vector<std::string> resume_command_line(int argc, char** argv);

}  // namespace matfit::app
