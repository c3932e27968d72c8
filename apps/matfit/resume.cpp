#include "resume.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "matfit/core/error.h"
#include "matfit/fitting/checkpoint.h"

namespace matfit::app {

using fitting::kCheckpointFile;
using fitting::read_checkpoint;

std::vector<std::string> resumable_args(int argc, char** argv) {
    std::vector<std::string> out;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "-o" || a == "--outdir") {
            ++i;  // and its value
            continue;
        }
        if (a == "--force" || a == "--resume-internal" || a == "--resume" || a == "--plot" || a == "-q" ||
            a == "--quiet" || a.rfind("--outdir=", 0) == 0)
            continue;
        if (a == "--threads") {  // results do not depend on it
            ++i;
            continue;
        }
        out.push_back(a);
    }
    return out;
}

Resume resume_command_line(int argc, char** argv) {
    if (argc < 2 || std::string(argv[1]) != "fit") return {};
    int at = -1;
    for (int i = 2; i < argc; ++i)
        if (std::string(argv[i]) == "--resume") at = i;
    if (at < 0) return {};
    if (at + 1 >= argc) throw InputError("--resume: expected the OUTDIR of the fit to continue");
    bool quiet = false;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (i == at || i == at + 1) continue;
        if (a == "-q" || a == "--quiet")
            quiet = true;
        else
            throw InputError("--resume: '" + a +
                             "': a resumed fit takes its settings from the checkpoint (only -q may be added)");
    }
    const std::string dir = std::filesystem::absolute(argv[at + 1]).lexically_normal().string();
    const fitting::Checkpoint c = read_checkpoint(dir);
    if (c.finished) {
        std::printf("%s: the fit finished; its results are there (nothing to resume)\n", dir.c_str());
        return {.finished = true};
    }
    std::error_code ec;
    std::filesystem::current_path(c.cwd, ec);
    if (ec)
        throw InputError(dir + "/" + kCheckpointFile + ": cwd: cannot change to " + c.cwd +
                         ", where the fit was started");
    std::vector<std::string> cmd{argv[0], "fit"};
    cmd.insert(cmd.end(), c.args.begin(), c.args.end());
    cmd.insert(cmd.end(), {"-o", dir, "--resume-internal"});
    if (quiet) cmd.push_back("-q");
    return {.command = cmd};
}

}  // namespace matfit::app
