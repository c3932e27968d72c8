// matfit study: the paper's section 3.3 experiment on any scene. Each value of each swept GA
// parameter, R fits with seeds seed, seed + 1, ... (the same seeds for every configuration, so
// configurations are compared on common random numbers); one target, one shading cache for all
// (per rank under mpirun, distribute.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>
#include <variant>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/image.h"
#include "matfit/core/json_reader.h"
#include "matfit/core/parallel.h"
#include "matfit/fit/objective.h"
#include "matfit/fit/parameter_space.h"
#include "matfit/optim/trace.h"
#include "matfit/render/material_io.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"
#include "distribute.h"
#include "interrupt.h"
#include "search.h"

namespace matfit::app {
namespace {

const std::vector<std::string> kSweepable = {"replacement", "crossover", "mutation", "mutation-range", "population",
                                             "generations"};

struct Sweep {
    std::string name;
    std::vector<double> values;
};

Sweep parse_sweep(const std::string& spec) {
    const auto eq = spec.find('=');
    Sweep s;
    s.name = spec.substr(0, eq);
    if (std::find(kSweepable.begin(), kSweepable.end(), s.name) == kSweepable.end()) {
        std::string msg = "--sweep: unknown GA parameter '" + s.name +
                          "' (expected replacement, crossover, mutation, mutation-range, population or generations)";
        if (const auto m = closest_match(s.name, kSweepable); !m.empty()) msg += "; did you mean '" + m + "'?";
        throw InputError(msg);
    }
    if (eq == std::string::npos || eq + 1 == spec.size())
        throw InputError("--sweep: '" + spec + "': expected NAME=v1,v2,...");
    std::stringstream ss(spec.substr(eq + 1));
    for (std::string v; std::getline(ss, v, ',');) {
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0' || !std::isfinite(x))
            throw InputError("--sweep: " + s.name + ": '" + v + "' is not a number");
        s.values.push_back(x);
    }
    return s;
}

void set_option(optim::GaOptions& ga, const std::string& name, double v) {
    if (name == "replacement") ga.replacement = v;
    else if (name == "crossover") ga.crossover = v;
    else if (name == "mutation") ga.mutation = v;
    else if (name == "mutation-range") ga.mutation_range = v;
    else if (name == "population") ga.population = static_cast<int>(std::lround(v));
    else ga.generations = static_cast<int>(std::lround(v));
}

}  // namespace

int run_study(const StudyArgs& args) {
    const Distribution dist;  // under mpirun: this process's rank
    ThreadLimit limit(args.threads);
    if (args.repeats < 1) throw InputError("--repeats: expected at least 1");
    if (args.init != "paper" && args.init != "random")
        throw InputError("--init: '" + args.init + "': expected 'paper' or 'random'");
    std::vector<Sweep> sweeps;
    for (const auto& s : args.sweeps) sweeps.push_back(parse_sweep(s));
    if (sweeps.empty()) sweeps.push_back({"none", {0}});  // the given options alone
    for (const auto& s : sweeps)
        for (double v : s.values) {
            if (s.name == "none") continue;
            if ((s.name == "population" || s.name == "generations") && v != std::round(v))
                throw InputError("--sweep: " + s.name + ": " + fmt(v) + ": expected a whole number");
            optim::GaOptions ga = args.ga;
            set_option(ga, s.name, v);
            if (const std::string err = ga.validate(); !err.empty()) throw InputError("--sweep: " + err);
        }
    if (const std::string err = args.ga.validate(); !err.empty()) throw InputError("--" + err);

    const Material truth_m = load_material(args.truth);
    const std::string model = std::holds_alternative<DipoleMaterial>(truth_m) ? "dipole" : "phong";
    if (!args.model.empty() && args.model != model)
        throw InputError("--model: " + args.model + " but the truth (" + args.truth + ") is a " + model + " material");
    ParameterSpace space = model == "dipole" ? ParameterSpace::dipole(std::get<DipoleMaterial>(truth_m)) : ParameterSpace::phong();
    for (const auto& f : args.fixes) space.fix(f);
    if (space.free_indices().empty()) throw InputError("--fix: every parameter is fixed; nothing to fit");
    SearchPlan plan = plan_search(args.optimizer, model, args.max_evaluations);
    check_search(plan, space);
    const std::vector<double> truth = space.from_material(truth_m);

    // OUTDIR/study-checkpoint.json: the settings and every finished fit's record, rewritten after
    // each fit (single process) so that --resume runs only the fits that are missing.
    const std::filesystem::path out(args.outdir);
    const std::string ckpt_file = (out / "study-checkpoint.json").string();
    std::map<std::size_t, std::string> done;  // job index -> record
    if (args.resume) {
        if (!std::filesystem::exists(ckpt_file))
            throw InputError(ckpt_file + ": not found: nothing to resume (a study writes it after each fit)");
        const Json c = parse_json_file(ckpt_file);
        if (!c.is_object() || !c.contains("args") || !c.contains("records") || !c["records"].is_object())
            throw InputError(ckpt_file + ": not a study checkpoint matfit wrote (start over with --force)");
        if (c["args"] != Json(args.argv))
            throw InputError(ckpt_file + ": the study there had other settings (" + c["args"].dump() +
                             "); resume it with the same ones, or start over with --force");
        for (const auto& [k, v] : c["records"].items()) done[std::stoul(k)] = v.get<std::string>();
    } else if (!args.force && (std::filesystem::exists(ckpt_file) || std::filesystem::exists(out / "study.csv"))) {
        throw InputError(args.outdir + ": holds a study already; add --resume to continue it (same settings) or --force to start over");
    }
    auto save_checkpoint = [&] {
        Json c;
        c["matfit_study_checkpoint"] = 1;
        c["args"] = args.argv;
        c["records"] = Json::object();
        for (const auto& [k, rec] : done) c["records"][std::to_string(k)] = rec;
        write_text_atomic(ckpt_file, c.dump(1) + "\n");
    };

    const Scene scene = load_scene(args.scene);
    const RayScene rays(scene);
    std::filesystem::create_directories(args.outdir);
    RenderOptions render_options;
    apply_dipole_args(args.dipole, render_options);
    if (model == "dipole" && dist.rank() == 0) warn_open_meshes(scene);
    std::string target_path = args.target;
    Target target;
    if (target_path.empty()) {  // every rank renders it (deterministic); rank 0 writes it
        target = Target{(out / "target.exr").string(), render(scene, rays, truth_m, render_options), false};
        if (dist.rank() == 0) write_image(target.file, target.image);
    } else {
        target = load_target(target_path, scene.camera);
    }
    const std::vector<std::uint32_t> pixels = objective_pixels(visible_pixels(scene, rays), {}, target.clipped);
    if (pixels.empty()) throw InputError(args.scene + ": the object covers no pixel of the camera");
    if (model == "dipole")
        std::tie(render_options.dipole_cache.eta_min, render_options.dipole_cache.eta_max) = space.range("eta");
    const ShadingCache cache(scene, rays, pixels, space.to_material(space.expand(space.free_paper_initial())), render_options);
    ImageObjective objective(cache, space, target);

    const auto& params = space.parameters();
    const auto free = space.free_indices();
    std::ostringstream csv;
    csv << "sweep,value,repeat,seed";
    for (std::size_t i : free) csv << "," << params[i].name << "_percent_error";
    csv << ",mean_percent_error,final_error,evaluations,seconds\n";
    std::ostringstream summary;
    summary << "sweep,value,fits,mean_percent_error,mean_percent_error_sd,final_error_mean,evaluations_mean,seconds_mean,"
               "seconds_sd\n";
    // Every (configuration, repeat) is a job; a job's record is "mean error evaluations seconds\n"
    // then its study.csv row. Under mpirun the jobs are spread over the ranks.
    struct Job {
        const Sweep* sweep;
        double value;
        int repeat;
    };
    std::vector<Job> jobs;
    for (const auto& s : sweeps)
        for (double v : s.values)
            for (int r = 0; r < args.repeats; ++r) jobs.push_back({&s, v, r});
    auto run_job = [&](const Job& job) {
        optim::GaOptions ga = args.ga;
        if (job.sweep->name != "none") set_option(ga, job.sweep->name, job.value);
        ga.seed = args.ga.seed + static_cast<std::uint64_t>(job.repeat);
        const optim::TracedObjective traced(objective);
        const SearchOutcome so = run_search(plan, objective, traced, space, cache, target, ga, args.init, true, {});
        const std::vector<double> best = space.expand(so.result.best);
        std::ostringstream row;
        row << job.sweep->name << "," << fmt(job.value) << "," << job.repeat << "," << ga.seed;
        double sum = 0;
        for (std::size_t i : free) {
            const double pct = truth[i] != 0 ? 100.0 * std::abs(best[i] - truth[i]) / std::abs(truth[i])
                                             : 100.0 * std::abs(best[i]);  // a zero truth: absolute, in %
            row << "," << fmt(pct);
            sum += pct;
        }
        const double mean_pct = sum / static_cast<double>(free.size());
        row << "," << fmt(mean_pct) << "," << fmt(so.result.best_error) << "," << so.result.evaluations << ","
            << fmt(so.result.seconds) << "\n";
        std::ostringstream rec;
        rec.precision(17);
        rec << mean_pct << " " << so.result.best_error << " " << so.result.evaluations << " " << so.result.seconds << "\n"
            << row.str();
        return rec.str();
    };
    // SIGINT/SIGTERM (one process): the current fit ends, what is finished is written, exit 130.
    std::optional<InterruptGuard> interrupt;
    if (dist.size() == 1) interrupt.emplace();
    std::vector<std::pair<std::size_t, std::string>> mine;
    for (std::size_t j = 0; j < jobs.size(); ++j) {
        if (!dist.mine(j)) continue;
        if (const auto it = done.find(j); it != done.end()) {
            mine.emplace_back(j, it->second);  // finished before: not run again
            continue;
        }
        if (interrupt && InterruptGuard::requested().load()) break;
        mine.emplace_back(j, run_job(jobs[j]));
        if (dist.size() == 1) {  // a single process writes study.csv after every fit: nothing lost
            done[j] = mine.back().second;
            save_checkpoint();
            std::string text = csv.str();
            for (const auto& [k, rec] : done) text += rec.substr(rec.find('\n') + 1);
            write_text_atomic((out / "study.csv").string(), text);
        }
    }
    if (interrupt && InterruptGuard::requested().load() && done.size() < jobs.size()) {
        std::fprintf(stderr, "matfit: interrupted (signal %d) after %zu of %zu fits: wrote %s/study.csv; matfit study "
                     "... --resume continues\n", InterruptGuard::signal_number(), done.size(), jobs.size(), args.outdir.c_str());
        return kInterruptedExit;
    }
    const std::vector<std::string> records = dist.gather(mine, jobs.size());
    if (dist.rank() != 0) return 0;
    if (dist.size() > 1) {
        for (std::size_t j = 0; j < records.size(); ++j) done[j] = records[j];
        save_checkpoint();
    }
    for (const auto& rec : records) csv << rec.substr(rec.find('\n') + 1);
    write_text_atomic((out / "study.csv").string(), csv.str());

    std::printf("%-15s %10s %6s %20s %12s\n", "sweep", "value", "fits", "mean % error (sd)", "seconds");
    auto mean = [](const std::vector<double>& x) {
        double t = 0;
        for (double e : x) t += e;
        return t / static_cast<double>(x.size());
    };
    auto sd = [&](const std::vector<double>& x) {
        const double m = mean(x);
        double t = 0;
        for (double e : x) t += (e - m) * (e - m);
        return x.size() > 1 ? std::sqrt(t / static_cast<double>(x.size() - 1)) : 0.0;
    };
    for (std::size_t j0 = 0; j0 < jobs.size(); j0 += static_cast<std::size_t>(args.repeats)) {
        std::vector<double> means, errs, evals, secs;
        for (std::size_t j = j0; j < j0 + static_cast<std::size_t>(args.repeats); ++j) {
            std::istringstream in(records[j]);
            double m = 0, e = 0, n = 0, t = 0;
            in >> m >> e >> n >> t;
            means.push_back(m);
            errs.push_back(e);
            evals.push_back(n);
            secs.push_back(t);
        }
        const Job& job = jobs[j0];
        summary << job.sweep->name << "," << fmt(job.value) << "," << means.size() << "," << fmt(mean(means)) << ","
                << fmt(sd(means)) << "," << fmt(mean(errs)) << "," << fmt(mean(evals)) << "," << fmt(mean(secs)) << ","
                << fmt(sd(secs)) << "\n";
        std::printf("%-15s %10s %6zu %12.4g (%6.3g) %12.3f\n", job.sweep->name.c_str(), fmt(job.value).c_str(), means.size(),
                    mean(means), sd(means), mean(secs));
    }
    write_text_atomic((out / "summary.csv").string(), summary.str());
    std::printf("wrote %s/{study.csv,summary.csv%s}\n", args.outdir.c_str(), args.target.empty() ? ",target.exr" : "");
    if (args.plot) {
        std::fflush(stdout);
        run_tool("--plot", "plot_study.py", args.outdir);  // Figure 1
    }
    return 0;
}

}  // namespace matfit::app
