// matfit study: the flags into a study (study/study.h), its jobs spread over MPI ranks
// (distribute.h), a checkpoint after every fit, study.csv and summary.csv.
#include <cstdio>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>

#include "commands.h"
#include "matfit/fitting/report.h"
#include "distribute.h"
#include "interrupt.h"
#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/image.h"
#include "matfit/core/json_reader.h"
#include "matfit/core/parallel.h"
#include "matfit/fit/objective.h"
#include "matfit/render/material_io.h"
#include "matfit/scene/scene_io.h"
#include "matfit/study/study.h"

namespace matfit::app {
namespace {

// OUTDIR/study-checkpoint.json: the settings and every finished fit's record, rewritten after
// each fit (single process) so that --resume runs only the fits that are missing.
constexpr int kStudyCheckpointVersion = 2;

std::map<std::size_t, study::Record> read_study_checkpoint(const std::string& file,
                                                           const std::vector<std::string>& argv, std::size_t jobs) {
    if (!std::filesystem::exists(file))
        throw InputError(file + ": not found: nothing to resume (a study writes it after each fit)");
    const Json c = parse_json_file(file);
    JsonObject o(c, file, "");
    if (!o.has("matfit_study_checkpoint") || o.integer("matfit_study_checkpoint") != kStudyCheckpointVersion)
        o.fail("matfit_study_checkpoint", "expected version " + std::to_string(kStudyCheckpointVersion) +
                                              " (not a study checkpoint this matfit wrote; start over with --force)");
    if (o.string_list("args") != argv)
        throw InputError(file + ": the study there had other settings (" + c["args"].dump() +
                         "); resume it with the same ones, or start over with --force");
    std::map<std::size_t, study::Record> done;
    JsonObject records = o.object("records");
    for (const auto& [k, v] : c["records"].items()) {
        char* end = nullptr;
        const unsigned long j = std::strtoul(k.c_str(), &end, 10);
        if (k.empty() || *end || j >= jobs) records.fail(k, "not a job of this study");
        done[j] = study::Record::from_json(records.raw(k), file);
    }
    o.finish();
    return done;
}

void write_study_checkpoint(const std::string& file, const std::vector<std::string>& argv,
                            const std::map<std::size_t, study::Record>& done) {
    Json c;
    c["matfit_study_checkpoint"] = kStudyCheckpointVersion;
    c["args"] = argv;
    c["records"] = Json::object();
    for (const auto& [k, rec] : done) c["records"][std::to_string(k)] = rec.to_json();
    write_text_atomic(file, c.dump(1) + "\n");
}

}  // namespace

int run_study(const StudyArgs& args) {
    const Distribution dist;  // under mpirun: this process's rank
    ThreadLimit limit(args.threads);
    if (args.repeats < 1) throw InputError("--repeats: expected at least 1");
    const fitting::Init init = fitting::parse_init(args.init);
    check_render_options(args.render);
    if (const std::string err = args.ga.validate(); !err.empty()) throw InputError("--" + err);
    std::vector<study::Sweep> sweeps;
    for (const auto& s : args.sweeps) sweeps.push_back(study::parse_sweep(s, args.ga));
    if (sweeps.empty()) sweeps.push_back({"none", {0}});  // the given options alone

    const Material truth_m = load_material(args.truth);
    const std::string model = model_name(truth_m);
    if (!args.model.empty() && args.model != model)
        throw InputError("--model: " + args.model + " but the truth (" + args.truth + ") is a " + model + " material");
    ParameterSpace space = ParameterSpace::for_material(truth_m);
    for (const auto& f : args.fixes) space.fix(f);
    if (space.free_indices().empty()) throw InputError("--fix: every parameter is fixed; nothing to fit");
    const fitting::SearchPlan plan = fitting::plan_search(args.optimizer, space, args.max_evaluations);
    const std::vector<double> truth = space.from_material(truth_m);
    const std::vector<study::Job> jobs = study::make_jobs(sweeps, args.repeats, args.ga.seed);

    const std::filesystem::path out(args.outdir);
    const std::string ckpt_file = (out / "study-checkpoint.json").string();
    std::map<std::size_t, study::Record> done;
    if (args.resume)
        done = read_study_checkpoint(ckpt_file, args.argv, jobs.size());
    else if (!args.force && (std::filesystem::exists(ckpt_file) || std::filesystem::exists(out / "study.csv")))
        throw InputError(
            args.outdir +
            ": holds a study already; add --resume to continue it (same settings) or --force to start over");

    if (!args.target.empty() && !args.views.empty())
        throw InputError("--view: the views' targets are rendered from the truth; --target gives one view's only");
    // The views: the positional scene, then each --view (targets rendered from the truth, or --target).
    std::vector<std::string> scene_files{args.scene};
    scene_files.insert(scene_files.end(), args.views.begin(), args.views.end());
    std::deque<Scene> scenes;
    std::deque<RayScene> rays;
    std::deque<Target> targets;
    std::vector<std::unique_ptr<ShadingCache>> caches;
    std::filesystem::create_directories(args.outdir);
    RenderOptions render_options = args.render;
    space.configure(render_options);
    const Material model_tag = space.to_material(space.expand(space.free_paper_initial()));
    for (std::size_t v = 0; v < scene_files.size(); ++v) {
        const std::string label = scene_files.size() > 1 ? "view " + std::to_string(v + 1) + ": " : "";
        scenes.push_back(load_scene(scene_files[v]));
        const Scene& scene = scenes.back();
        rays.emplace_back(scene);
        if (dist.rank() == 0)
            std::visit([&](const auto& m) { ModelTraits<std::decay_t<decltype(m)>>::warn_about(scene); }, truth_m);
        if (args.target.empty()) {  // every rank renders it (deterministic); rank 0 writes it
            const std::string name = v == 0 ? "target.exr" : "target_" + std::to_string(v + 1) + ".exr";
            targets.push_back(Target{(out / name).string(), render(scene, rays.back(), truth_m, args.render), false});
            if (dist.rank() == 0) write_image(targets.back().file, targets.back().image);
        } else {
            targets.push_back(load_target(args.target, scene.camera));
        }
        const std::vector<std::uint32_t> pixels =
            objective_pixels(visible_pixels(scene, rays.back()), {}, targets.back().clipped);
        if (pixels.empty())
            throw InputError(label + scene_files[v] + ": the object covers no pixel of the camera");
        caches.push_back(std::make_unique<ShadingCache>(scene, rays.back(), pixels, model_tag, render_options));
    }
    std::vector<const ShadingCache*> cache_list;
    std::vector<const Target*> target_list;
    for (std::size_t v = 0; v < caches.size(); ++v) {
        cache_list.push_back(caches[v].get());
        target_list.push_back(&targets[v]);
    }
    MultiViewObjective objective(cache_list, target_list, space);
    const study::Problem problem{plan, objective, space, objective.views(), args.ga, init, truth};

    const std::string header = study::csv_header(space);
    auto write_csv = [&](const std::map<std::size_t, study::Record>& records) {
        std::string text = header;
        for (const auto& [j, rec] : records) text += study::csv_row(jobs[j], rec);
        write_text_atomic((out / "study.csv").string(), text);
    };
    // SIGINT/SIGTERM (one process): the current fit ends, what is finished is written, exit 130.
    std::optional<InterruptGuard> interrupt;
    if (dist.size() == 1) interrupt.emplace();
    std::vector<std::pair<std::size_t, std::string>> mine;  // this rank's records, as JSON text
    for (std::size_t j = 0; j < jobs.size(); ++j) {
        if (!dist.mine(j)) continue;
        if (const auto it = done.find(j); it != done.end()) {
            mine.emplace_back(j, it->second.to_json().dump());  // finished before: not run again
            continue;
        }
        if (interrupt && InterruptGuard::requested().load()) break;
        const study::Record rec = study::run_job(problem, jobs[j]);
        mine.emplace_back(j, rec.to_json().dump());
        if (dist.size() == 1) {  // a single process writes study.csv after every fit: nothing lost
            done[j] = rec;
            write_study_checkpoint(ckpt_file, args.argv, done);
            write_csv(done);
        }
    }
    if (interrupt && InterruptGuard::requested().load() && done.size() < jobs.size()) {
        std::fprintf(stderr,
                     "matfit: interrupted (signal %d) after %zu of %zu fits: wrote %s/study.csv; matfit study "
                     "... --resume continues\n",
                     InterruptGuard::signal_number(), done.size(), jobs.size(), args.outdir.c_str());
        return kInterruptedExit;
    }
    const std::vector<std::string> gathered = dist.gather(mine, jobs.size());
    if (dist.rank() != 0) return 0;
    std::vector<study::Record> records;
    for (std::size_t j = 0; j < gathered.size(); ++j) {
        records.push_back(study::Record::from_json(parse_json_text(gathered[j], "study record"), "study record"));
        done[j] = records.back();
    }
    if (dist.size() > 1) write_study_checkpoint(ckpt_file, args.argv, done);
    write_csv(done);

    const std::vector<study::ConfigurationSummary> summary = study::summarise(jobs, records, args.repeats);
    std::printf("%-15s %10s %6s %20s %12s\n", "sweep", "value", "fits", "mean % error (sd)", "seconds");
    for (const auto& c : summary)
        std::printf("%-15s %10s %6zu %12.4g (%6.3g) %12.3f\n", c.sweep.c_str(), csv_number(c.value).c_str(), c.fits,
                    c.mean_percent_error, c.mean_percent_error_sd, c.seconds_mean);
    write_text_atomic((out / "summary.csv").string(), study::summary_csv(summary));
    std::printf("wrote %s/{study.csv,summary.csv%s}\n", args.outdir.c_str(), args.target.empty() ? ",target.exr" : "");
    if (args.plot) {
        std::fflush(stdout);
        run_tool("--plot", "plot_study.py", args.outdir);  // Figure 1
    }
    if (args.report) std::printf("wrote %s\n", fitting::write_study_report(args.outdir).c_str());
    return 0;
}

}  // namespace matfit::app
