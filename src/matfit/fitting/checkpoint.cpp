#include "matfit/fitting/checkpoint.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/json_reader.h"

namespace matfit::fitting {
namespace {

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

// A hexadecimal float as written by hex().
double parse_hex(const JsonObject& o, const std::string& key, const std::string& s) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end == s.c_str() || *end) o.fail(key, "'" + s + "' is not a number");
    return v;
}
double hex_number(JsonObject& o, const std::string& key) { return parse_hex(o, key, o.string(key)); }
std::vector<double> hex_numbers(JsonObject& o, const std::string& key) {
    std::vector<double> v;
    for (const auto& s : o.string_list(key)) v.push_back(parse_hex(o, key, s));
    return v;
}

}  // namespace

void write_checkpoint(const std::string& outdir, const Checkpoint& c) {
    Json j;
    j["matfit_checkpoint"] = kCheckpointVersion;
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
            s["history"].push_back({{"generation", h.generation},
                                    {"evaluations", h.evaluations},
                                    {"best_error", hex(h.best_error)},
                                    {"mean_error", hex(h.mean_error)},
                                    {"best", hex_list(h.best)},
                                    {"seconds", hex(h.seconds)}});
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
    JsonObject o(j, file, "");
    if (!o.has("matfit_checkpoint") || o.integer("matfit_checkpoint") != kCheckpointVersion)
        o.fail("matfit_checkpoint", "expected version " + std::to_string(kCheckpointVersion) +
                                        " (not a checkpoint this matfit wrote; start over)");
    Checkpoint c;
    c.args = o.string_list("args");
    c.cwd = o.string("cwd");
    c.finished = o.boolean("finished");
    if (o.has("ga")) {
        JsonObject s = o.object("ga");
        optim::GaState g;
        g.generation = s.integer("generation");
        g.evaluations = s.count("evaluations");
        g.seconds = hex_number(s, "seconds");
        const Json& genes = s.raw("genes");
        if (!genes.is_array()) s.fail("genes", "expected a list of chromosomes");
        for (std::size_t i = 0; i < genes.size(); ++i) {
            const Json wrapped = {{"x", genes[i]}};
            JsonObject row(wrapped, file, s.field("genes[" + std::to_string(i) + "]"));
            g.genes.push_back(hex_numbers(row, "x"));
        }
        g.errors = hex_numbers(s, "errors");
        for (JsonObject& h : s.object_list("history")) {
            optim::GaGeneration x;
            x.generation = h.integer("generation");
            x.evaluations = h.count("evaluations");
            x.best_error = hex_number(h, "best_error");
            x.mean_error = hex_number(h, "mean_error");
            x.best = hex_numbers(h, "best");
            x.seconds = hex_number(h, "seconds");
            h.finish();
            g.history.push_back(std::move(x));
        }
        s.finish();
        c.ga = std::move(g);
    }
    JsonObject t = o.object("trace");
    c.trace_evaluations = t.count("evaluations");
    c.trace_seconds = hex_number(t, "seconds");
    for (JsonObject& e : t.object_list("improvements")) {
        optim::TracedObjective::Entry x;
        x.evaluation = e.count("evaluation");
        x.seconds = hex_number(e, "seconds");
        x.error = hex_number(e, "error");
        x.x = hex_numbers(e, "x");
        e.finish();
        c.trace.push_back(std::move(x));
    }
    t.finish();
    o.finish();
    return c;
}

}  // namespace matfit::fitting
