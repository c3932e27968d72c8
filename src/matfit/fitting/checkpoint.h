// OUTDIR/checkpoint.json: what a fit resumes from (`matfit fit --resume OUTDIR`). Written
// atomically (temporary file, then rename) at the start of a fit and after every generation of the
// GA: the settings the fit was started with (the caller's, kept as given), the GA's state and the
// trace so far. Numbers are C99 hexadecimal floats, so a resumed run sees bit-identical values.
// The format carries its version ("matfit_checkpoint"), checked when read.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "matfit/optim/ga.h"
#include "matfit/optim/trace.h"

namespace matfit::fitting {

inline constexpr int kCheckpointVersion = 1;
inline constexpr const char* kCheckpointFile = "checkpoint.json";

struct Checkpoint {
    std::vector<std::string> args;                     // the settings the fit was started with (the CLI: its arguments)
    std::string cwd;                                   // the folder they were given in (relative paths)
    std::optional<optim::GaState> ga;                  // absent before the first generation, or for other methods
    std::vector<optim::TracedObjective::Entry> trace;  // improvements so far
    std::size_t trace_evaluations = 0;
    double trace_seconds = 0;
    bool finished = false;  // the fit completed and wrote its results
};

void write_checkpoint(const std::string& outdir, const Checkpoint& c);
// InputError naming the file and the field when it is missing, not JSON, of another version, or
// damaged.
Checkpoint read_checkpoint(const std::string& outdir);

}  // namespace matfit::fitting
