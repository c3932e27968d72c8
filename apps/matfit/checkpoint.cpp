#include "checkpoint.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/json_reader.h"

namespace matfit::app {
namespace {

constexpr int kVersion = 1;

std::string hex(double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%a", v);
    return buf;
}

Json hex_list(const std::vector<double>& v) {
    Json a = Json::array();
    for (double x : v) a.push_back(hex(x));
    return a;
}

struct Reader {
    std::string file;
    [[noreturn]] void fail(const std::string& what) const {
        throw InputError(file + ": " + what + " (not a checkpoint matfit wrote, or a damaged one; start over with --force)");
    }
    double number(const Json& j) const {
        if (!j.is_string()) fail("expected a hexadecimal number, found " + j.dump());
        const std::string s = j.get<std::string>();
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (end == s.c_str() || *end) fail("'" + s + "' is not a number");
        return v;
    }
    std::vector<double> list(const Json& j) const {
        if (!j.is_array()) fail("expected a list of numbers");
        std::vector<double> v;
        for (const auto& x : j) v.push_back(number(x));
        return v;
    }
    const Json& at(const Json& j, const char* key) const {
        if (!j.is_object() || !j.contains(key)) fail(std::string("missing '") + key + "'");
        return j.at(key);
    }
    int integer(const Json& j, const char* what) const {
        if (!j.is_number_integer()) fail(std::string("'") + what + "' is not an integer");
        return j.get<int>();
    }
    std::size_t count(const Json& j) const {
        if (!j.is_number_unsigned()) fail("expected a count, found " + j.dump());
        return j.get<std::size_t>();
    }
};

}  // namespace

void write_checkpoint(const std::string& outdir, const Checkpoint& c) {
    Json j;
    j["matfit_checkpoint"] = kVersion;
    j["args"] = c.args;
    j["cwd"] = c.cwd;
    j["finished"] = c.finished;
    if (c.ga) {
        const optim::GaState& g = *c.ga;
        Json& s = j["ga"];
        s["generation"] = g.generation;
        s["evaluations"] = g.evaluations;
        s["seconds"] = hex(g.seconds);
        s["genes"] = Json::array();
        for (const auto& genes : g.genes) s["genes"].push_back(hex_list(genes));
        s["errors"] = hex_list(g.errors);
        s["history"] = Json::array();
        for (const auto& h : g.history)
            s["history"].push_back({{"generation", h.generation}, {"evaluations", h.evaluations},
                                    {"best_error", hex(h.best_error)}, {"mean_error", hex(h.mean_error)},
                                    {"best", hex_list(h.best)}, {"seconds", hex(h.seconds)}});
    }
    Json& t = j["trace"];
    t["evaluations"] = c.trace_evaluations;
    t["seconds"] = hex(c.trace_seconds);
    t["improvements"] = Json::array();
    for (const auto& e : c.trace)
        t["improvements"].push_back(
            {{"evaluation", e.evaluation}, {"seconds", hex(e.seconds)}, {"error", hex(e.error)}, {"x", hex_list(e.x)}});
    write_text_atomic((std::filesystem::path(outdir) / kCheckpointFile).string(), j.dump() + "\n");
}

Checkpoint read_checkpoint(const std::string& outdir) {
    const std::string file = (std::filesystem::path(outdir) / kCheckpointFile).string();
    if (!std::filesystem::exists(file))
        throw InputError(file + ": not found: nothing to resume (a fit writes it into its OUTDIR when it starts)");
    const Json j = parse_json_file(file);
    const Reader r{file};
    if (!j.is_object() || !j.contains("matfit_checkpoint") || j["matfit_checkpoint"] != kVersion)
        r.fail("expected matfit_checkpoint " + std::to_string(kVersion));
    Checkpoint c;
    const Json& args = r.at(j, "args");
    if (!args.is_array()) r.fail("'args' is not a list");
    for (const auto& a : args) {
        if (!a.is_string()) r.fail("'args' holds a non-string");
        c.args.push_back(a.get<std::string>());
    }
    if (!r.at(j, "cwd").is_string()) r.fail("'cwd' is not a string");
    c.cwd = j["cwd"].get<std::string>();
    c.finished = r.at(j, "finished").is_boolean() && j["finished"].get<bool>();
    if (j.contains("ga")) {
        const Json& s = j["ga"];
        optim::GaState g;
        g.generation = r.integer(r.at(s, "generation"), "generation");
        g.evaluations = r.count(r.at(s, "evaluations"));
        g.seconds = r.number(r.at(s, "seconds"));
        for (const auto& genes : r.at(s, "genes")) g.genes.push_back(r.list(genes));
        g.errors = r.list(r.at(s, "errors"));
        for (const auto& h : r.at(s, "history")) {
            optim::GaGeneration x;
            x.generation = r.integer(r.at(h, "generation"), "generation");
            x.evaluations = r.count(r.at(h, "evaluations"));
            x.best_error = r.number(r.at(h, "best_error"));
            x.mean_error = r.number(r.at(h, "mean_error"));
            x.best = r.list(r.at(h, "best"));
            x.seconds = r.number(r.at(h, "seconds"));
            g.history.push_back(std::move(x));
        }
        c.ga = std::move(g);
    }
    const Json& t = r.at(j, "trace");
    c.trace_evaluations = r.count(r.at(t, "evaluations"));
    c.trace_seconds = r.number(r.at(t, "seconds"));
    for (const auto& e : r.at(t, "improvements")) {
        optim::TracedObjective::Entry x;
        x.evaluation = r.count(r.at(e, "evaluation"));
        x.seconds = r.number(r.at(e, "seconds"));
        x.error = r.number(r.at(e, "error"));
        x.x = r.list(r.at(e, "x"));
        c.trace.push_back(std::move(x));
    }
    return c;
}

std::vector<std::string> resumable_args(int argc, char** argv) {
    std::vector<std::string> out;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "-o" || a == "--outdir") {
            ++i;  // and its value
            continue;
        }
        if (a == "--force" || a == "--resume-internal" || a == "--resume" || a == "--plot" || a == "-q" || a == "--quiet" ||
            a.rfind("--outdir=", 0) == 0)
            continue;
        if (a == "--threads") {  // results do not depend on it
            ++i;
            continue;
        }
        out.push_back(a);
    }
    return out;
}

std::vector<std::string> resume_command_line(int argc, char** argv) {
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
        if (a == "-q" || a == "--quiet") quiet = true;
        else throw InputError("--resume: '" + a + "': a resumed fit takes its settings from the checkpoint (only -q may be added)");
    }
    const std::string dir = std::filesystem::absolute(argv[at + 1]).lexically_normal().string();
    const Checkpoint c = read_checkpoint(dir);
    if (c.finished) {
        std::printf("%s: the fit finished; its results are there (nothing to resume)\n", dir.c_str());
        std::exit(0);
    }
    std::error_code ec;
    std::filesystem::current_path(c.cwd, ec);
    if (ec) throw InputError(dir + "/" + kCheckpointFile + ": cwd: cannot change to " + c.cwd + ", where the fit was started");
    std::vector<std::string> cmd{argv[0], "fit"};
    cmd.insert(cmd.end(), c.args.begin(), c.args.end());
    cmd.insert(cmd.end(), {"-o", dir, "--resume-internal"});
    if (quiet) cmd.push_back("-q");
    return cmd;
}

}  // namespace matfit::app
