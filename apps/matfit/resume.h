// `matfit fit --resume OUTDIR`: the command line a fit was started with, kept in its checkpoint
// (fitting/checkpoint.h), run again from the folder it was started in.
#pragma once

#include <string>
#include <vector>

namespace matfit::app {

// The settings to keep in a checkpoint: argv after the command without -o/--outdir, --force,
// --resume, --threads, --plot and -q (which change where and how, not what is computed).
std::vector<std::string> resumable_args(int argc, char** argv);

// What `matfit fit --resume OUTDIR [-q]` runs instead.
struct Resume {
    bool finished = false;              // the fit finished already: nothing to run (main exits 0)
    std::vector<std::string> command;   // else the checkpoint's arguments, -o OUTDIR made absolute
};
// `command` is empty when argv is not a resume. Changes to the folder the fit was started in
// (relative paths). InputError for anything else next to --resume, or a checkpoint that cannot be
// read.
Resume resume_command_line(int argc, char** argv);

}  // namespace matfit::app
