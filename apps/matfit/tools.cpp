// The plotting tools (tools/*.py, matplotlib) run from the commands that offer them.
#include <cstdlib>
#include <string>

#include "commands.h"
#include "matfit/core/error.h"

namespace matfit::app {
namespace {

// 'text' for /bin/sh, single quotes escaped.
std::string shell_quote(const std::string& text) {
    std::string q = "'";
    for (char c : text) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

}  // namespace

void run_tool(const std::string& flag, const std::string& script, const std::string& dir) {
    const char* py = std::getenv("MATFIT_PYTHON");
    const std::string cmd = shell_quote(py && *py ? py : "/usr/bin/python3") + " " +
                            shell_quote(std::string(MATFIT_TOOLS_DIR) + "/" + script) + " " + shell_quote(dir);
    if (std::system(cmd.c_str()) != 0)
        throw InputError(flag + ": " + cmd + " failed (it needs python3-matplotlib: scripts/install-deps.sh)");
}

}  // namespace matfit::app
