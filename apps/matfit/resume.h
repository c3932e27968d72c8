// `matfit fit --resume OUTDIR`: the command line a fit was started with, kept in its checkpoint
// (fitting/checkpoint.h), run again from the folder it was started in.
#pragma once

#include <string>
#include <vector>

namespace matfit::app {

// The settings to keep in a checkpoint: argv after the command without -o/--outdir, --force,
// --resume, --threads, --plot and -q (which change where and how, not what is computed).
std::vector<std::string> resumable_args(int argc, char** argv);

// `matfit fit --resume OUTDIR [-q]`: the command line to run instead (the checkpoint's arguments,
// -o OUTDIR made absolute), after changing to the folder they were given in; empty when argv is
// not a resume; {"--finished"} (after saying so) for a fit that already finished, which main()
// answers with exit 0. InputError for anything else
// next to --resume, or a checkpoint that cannot be read.
std::vector<std::string> resume_command_line(int argc, char** argv);

}  // namespace matfit::app
