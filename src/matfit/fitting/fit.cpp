#include "matfit/fitting/fit.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/format.h"
#include "matfit/core/image.h"
#include "matfit/core/parallel.h"
#include "matfit/fitting/checkpoint.h"
#include "matfit/optim/local.h"
#include "matfit/render/lighting.h"
#include "matfit/render/material_io.h"

namespace matfit::fitting {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The process's peak resident set so far (getrusage: kilobytes on Linux).
double peak_rss_mib() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) / 1024.0;
}

std::string progress_name(int generation) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "gen_%03d.png", generation);
    return buf;
}

Termination termination_from(const std::string& stop_reason) {
    for (Termination t : {Termination::generations, Termination::target_error, Termination::time_limit,
                          Termination::evaluations, Termination::skipped, Termination::interrupted})
        if (stop_reason == termination_name(t)) return t;
    throw InternalError("fit: unknown stop reason '" + stop_reason + "'");
}

// The brightest light's irradiance at the middle of the scene (the upper bound of a fitted
// ambient radiance: a sky as bright as that light; at least 1).
double brightest_irradiance(const Scene* scene) {
    double most = 1;
    if (!scene) return most;
    const Bounds3 b = scene_bounds(*scene);
    const Vec3 centre = 0.5 * (b.lo + b.hi);
    for (const Light& l : scene->lights) {
        const Rgb e = incidence(l, centre).intensity;
        most = std::max({most, e.r, e.g, e.b});
    }
    return most;
}

// The parameter space the options describe: the model, its settings, the exposure, the ambient
// light, the fixes.
ParameterSpace space_for(const FitOptions& o, const Scene* scene = nullptr, std::size_t views = 1) {
    ParameterSpace space = ParameterSpace::for_material(o.model);
    if (o.fit_exposure) space.add_exposure(views);
    if (o.fit_ambient) {
        if (const auto* d = std::get_if<DipoleMaterial>(&o.model); d && !d->multiple)
            throw InputError("--fit-ambient: ambient light reaches the translucent model's multiple scattering only; "
                             "add 'multiple' to --components");
        space.add_ambient(brightest_irradiance(scene));
    }
    for (const auto& f : o.fixes) space.fix(f);
    if (space.free_indices().empty()) throw InputError("--fix: every parameter is fixed; nothing to fit");
    return space;
}

// The output folder: refused when it holds a fit unless resuming or overwriting.
void prepare_output_dir(const FitOptions& o) {
    const std::filesystem::path out(o.output_dir);
    if (!o.resume && !o.overwrite) {
        for (const char* f : {"result.json", kCheckpointFile})
            if (std::filesystem::exists(out / f))
                throw InputError(o.output_dir + ": holds a fit already (" + f + "); matfit fit --resume " +
                                 o.output_dir + " continues it, --force starts over");
    }
    std::filesystem::create_directories(out);
}

// A fit's state while it runs: what the search and the refinement share.
struct Run {
    const FitInputs& in;
    const FitOptions& opt;
    const ProgressCallback& progress;
    ParameterSpace space;
    SearchPlan plan;
    RenderOptions render;
    Clock::time_point t0 = Clock::now();

    void say(Progress::Event event, const std::string& text, FitSummary& summary) const {
        if (event == Progress::Event::warning) summary.warnings.push_back(text);
        if (progress) progress(Progress{.event = event, .summary = text});
    }
};

// The render of a full parameter vector as the objective sees it (times --fit-exposure's scale).
Image image_of(const ShadingCache& cache, const ParameterSpace& space, const std::vector<double>& full,
               std::size_t view = 0) {
    const std::optional<Rgb> ambient = space.ambient(full);
    Image img = cache.image(space.to_material(full), ambient ? &*ambient : nullptr);
    const double scale = space.exposure(full, view);
    for (float& v : img.pixels) v = static_cast<float>(v * scale);
    return img;
}

// One strip per view, top to bottom (a multi-view fit's best.png and progress images).
Image views_image(std::span<const ShadingCache* const> caches, const ParameterSpace& space,
                  const std::vector<double>& full) {
    if (caches.size() == 1) return image_of(*caches[0], space, full);
    std::vector<Image> strips;
    int width = 0, height = 0;
    for (std::size_t v = 0; v < caches.size(); ++v) {
        const ShadingCache* c = caches[v];
        strips.push_back(image_of(*c, space, full, v));
        width = std::max(width, strips.back().width);
        height += strips.back().height;
    }
    Image out(width, height);
    int y0 = 0;
    for (const Image& st : strips) {
        for (int y = 0; y < st.height; ++y)
            for (int x = 0; x < st.width; ++x)
                out.set(static_cast<std::size_t>(y0 + y) * width + x, st.at(static_cast<std::size_t>(y) * st.width + x));
        y0 += st.height;
    }
    return out;
}

// One view while the fit runs: its inputs, rays, objective pixels and tables.
struct ViewState {
    const Scene* scene = nullptr;
    const Target* target = nullptr;
    std::string scene_file, mask_file;
    std::span<const std::uint8_t> mask;
    std::unique_ptr<RayScene> rays;
    std::vector<std::uint32_t> pixels;
    std::unique_ptr<ShadingCache> cache;
    std::size_t clipped = 0;
    bool keep_clipped = false;
};

std::vector<const ShadingCache*> caches_of(const std::vector<ViewState>& views) {
    std::vector<const ShadingCache*> out;
    for (const auto& v : views) out.push_back(v.cache.get());
    return out;
}

// One point spacing serves every candidate (the translucent model's max spacing, 1 mm): a medium
// whose diffusion length is shorter needs finer points (docs/models.md). When the result asks for
// a spacing well below the one used, the tables are rebuilt at that spacing and BOBYQA polishes the
// result on them with what is left of the budget (plans with a local stage only: --optimizer ga
// stays the paper's GA exactly).
std::vector<std::unique_ptr<ShadingCache>> refine(const Run& run, const std::vector<ViewState>& views,
                                                  const Material& model_tag, optim::GaResult& result,
                                                  FitSummary& summary,
                                                  std::unique_ptr<MultiViewObjective>& fine_objective) {
    if (!run.plan.local) return {};
    const Material found = run.space.to_material(run.space.expand(result.best));
    const std::optional<double> want_mm = std::visit(
        [&](const auto& m) { return ModelTraits<std::decay_t<decltype(m)>>::refined_spacing_mm(m, run.render); },
        found);
    if (!want_mm) return {};
    const std::size_t n = result.best.size(), left = run.plan.local_budget(result.evaluations);
    if (left < 2 * n + 2) {
        run.say(Progress::Event::warning,
                format("the fitted medium wants a point spacing of %.3g mm but the fit used %.3g mm and no evaluations "
                       "are left to refine it (raise --max-evaluations or lower --max-spacing)",
                       *want_mm, run.render.dipole.max_spacing_mm),
                summary);
        return {};
    }
    const auto t_fine = Clock::now();
    RenderOptions fine = run.render;
    fine.dipole.spacing_mm = *want_mm;
    std::vector<std::unique_ptr<ShadingCache>> fine_caches;
    std::vector<const ShadingCache*> caches;
    std::vector<const Target*> targets;
    for (const ViewState& v : views) {
        fine_caches.push_back(std::make_unique<ShadingCache>(*v.scene, *v.rays, v.pixels, model_tag, fine));
        caches.push_back(fine_caches.back().get());
        targets.push_back(v.target);
    }
    fine_objective = std::make_unique<MultiViewObjective>(caches, targets, run.space);
    fine_objective->set_parallel_pixels(true);
    const double fine_setup_s = seconds_since(t_fine);
    // A polish (BOBYQA): the result is already close.
    const optim::LocalOptions lo{
        .max_evaluations = left, .initial_step = 0.01, .x_tolerance = run.plan.local_tolerance};
    const optim::LocalResult lr = refine_local(*fine_objective, run.space.free_bounds(), result.best, lo);
    result.best = lr.best;
    result.best_error = lr.best_error;
    result.evaluations += lr.evaluations;
    result.seconds += lr.seconds;
    summary.refinement = Refinement{.spacing_mm = *want_mm,
                                    .setup_seconds = fine_setup_s,
                                    .evaluations = lr.evaluations,
                                    .start_error = lr.start_error,
                                    .final_error = lr.best_error,
                                    .stop_reason = lr.stop_reason};
    if (run.progress)
        run.progress(
            Progress{.event = Progress::Event::stage,
                     .stage = "refinement",
                     .summary = format("refined: point spacing %.3g mm (%.2fs set-up), bobyqa %zu evaluations, "
                                       "error %.6e -> %.6e",
                                       *want_mm, fine_setup_s, lr.evaluations, lr.start_error, lr.best_error)});
    return fine_caches;
}

// The summary's record of what the fit was given.
FitSummary start_summary(const FitInputs& in, const FitOptions& opt, const ParameterSpace& space,
                         const SearchPlan& plan) {
    FitSummary summary;
    summary.options = opt;
    summary.scene_file = in.scene_file;
    summary.target_file = in.target.file;
    summary.mask_file = in.mask_file;
    summary.target_ldr = in.target.ldr;
    summary.target_encoded = in.target.encoded();
    summary.plan = plan;
    if (in.truth) summary.truth = space.from_material(*in.truth);
    return summary;
}

// The objective's pixels: visible, inside the mask, and (unless asked) not clipped by the target:
// clipped pixels (integer images at >= 99% of full scale) say nothing about the material beyond
// "bright". Counts the object's clipped pixels into the view. `label`: how messages name the view.
void fit_pixels(ViewState& v, const std::string& label) {
    const std::vector<std::uint32_t> visible = visible_pixels(*v.scene, *v.rays);
    const Target& t = *v.target;
    v.pixels = objective_pixels(
        visible, v.mask, v.keep_clipped ? std::span<const std::uint8_t>{} : std::span<const std::uint8_t>(t.clipped));
    for (std::uint32_t p : visible) v.clipped += !t.clipped.empty() && t.clipped[p] && (v.mask.empty() || v.mask[p]);
    if (v.pixels.empty())
        throw InputError(label + v.scene_file + ": the object covers no pixel of the camera" +
                         std::string(v.mask.empty() ? "" : " inside the mask"));
}

// The output folder: material.json, best.png (on the final tables), the last generation's image
// if the progress images missed it, history.csv, trace.csv, result.json, and the checkpoint
// marked finished (unless the fit was interrupted: then it stays resumable).
void write_outputs(const FitSummary& summary, std::span<const ShadingCache* const> caches,
                   std::span<const ShadingCache* const> final_caches, const FitOptions& opt, Checkpoint& checkpoint) {
    const std::filesystem::path out(opt.output_dir);
    const ParameterSpace& space = summary.space;
    write_material((out / "material.json").string(), summary.material);
    write_image((out / "best.png").string(), views_image(final_caches, space, summary.best));
    if (opt.progress_every > 0 && !summary.history.empty() && summary.generations % opt.progress_every != 0)
        write_image((out / progress_name(summary.history.back().generation)).string(),
                    views_image(caches, space, space.expand(summary.history.back().best)));
    write_text_atomic((out / "history.csv").string(), summary.history_csv());
    write_text_atomic((out / "trace.csv").string(), summary.trace_csv());
    write_text_atomic((out / "result.json").string(), summary.to_json().dump(2) + "\n");
    if (!summary.interrupted()) {
        checkpoint.finished = true;
        write_checkpoint(opt.output_dir, checkpoint);
    }
}

}  // namespace

const char* termination_name(Termination t) {
    switch (t) {
        case Termination::generations:
            return "generations";
        case Termination::target_error:
            return "target_error";
        case Termination::time_limit:
            return "time_limit";
        case Termination::evaluations:
            return "evaluations";
        case Termination::skipped:
            return "skipped";
        case Termination::interrupted:
            return "interrupted";
    }
    return "?";
}

std::optional<double> percent_error(double fit, double truth) {
    if (truth == 0) return std::nullopt;
    return 100.0 * std::abs(fit - truth) / std::abs(truth);
}

std::string FitOptions::validate() const {
    if (std::string err = ga.validate(); !err.empty()) return err;
    if (std::string err = render.validate(); !err.empty()) return err;
    std::ostringstream os;
    if (!(pixel_noise < 0 || (pixel_noise <= 1 && std::isfinite(pixel_noise))))
        os << "pixel-noise: " << pixel_noise << ": expected a standard deviation in [0, 1] (display units)";
    else if (!(model_error >= 0 && model_error <= 0.5))
        os << "model-error: " << model_error << ": expected a relative model-data difference in [0, 0.5]";
    else if (!(local_tolerance > 0 && local_tolerance < 1))
        os << "local-tolerance: " << local_tolerance << ": expected a fraction of the box width in (0, 1)";
    else if (progress_every < 0)
        os << "progress-every: " << progress_every << ": expected >= 0 (0 = never)";
    else if (threads < 0)
        os << "threads: " << threads << ": expected >= 0 (0 = all cores)";
    else if (resume && output_dir.empty())
        os << "resume: expected an output folder to resume";
    return os.str();
}

void check_options(const FitOptions& opt) {
    if (const std::string err = opt.validate(); !err.empty()) throw InputError("--" + err);
    plan_search(opt.optimizer, space_for(opt), opt.max_evaluations);
}

FitSummary fit(const FitInputs& in, const FitOptions& opt, const ProgressCallback& progress,
               const std::atomic<bool>* stop) {
    const ThreadLimit limit(opt.threads);
    // Every option before any work.
    if (const std::string err = opt.validate(); !err.empty()) throw InputError("--" + err);
    Run run{in, opt, progress, space_for(opt, &in.scene, 1 + in.more_views.size()), {}, opt.render};
    run.plan = plan_search(opt.optimizer, run.space, opt.max_evaluations);
    run.plan.local_tolerance = opt.local_tolerance;
    FitSummary summary = start_summary(in, opt, run.space, run.plan);
    const ParameterSpace& space = run.space;

    const bool write = !opt.output_dir.empty();
    const std::filesystem::path out(opt.output_dir);
    std::optional<Checkpoint> resumed;
    Checkpoint checkpoint;
    if (write) {
        if (opt.resume) resumed = read_checkpoint(opt.output_dir);
        prepare_output_dir(opt);
        checkpoint.args = opt.settings;
        checkpoint.cwd = std::filesystem::current_path().string();
        if (!resumed)
            write_checkpoint(opt.output_dir, checkpoint);  // resumable from the start (methods without generations)
    }

    // The views: the first from scene/target, then the others.
    std::vector<ViewState> views(1 + in.more_views.size());
    views[0].scene = &in.scene;
    views[0].target = &in.target;
    views[0].scene_file = in.scene_file;
    views[0].mask = in.mask;
    views[0].mask_file = in.mask_file;
    views[0].keep_clipped = in.keep_clipped.value_or(opt.keep_clipped);
    for (std::size_t v = 0; v < in.more_views.size(); ++v) {
        const FitViewInput& mv = in.more_views[v];
        MATFIT_CHECK(mv.scene && mv.target);
        views[v + 1].scene = mv.scene;
        views[v + 1].target = mv.target;
        views[v + 1].scene_file = mv.scene_file;
        views[v + 1].mask = mv.mask;
        views[v + 1].mask_file = mv.mask_file;
        views[v + 1].keep_clipped = mv.keep_clipped.value_or(opt.keep_clipped);
    }
    const bool several = views.size() > 1;
    auto label = [&](std::size_t v) { return several ? "view " + std::to_string(v + 1) + ": " : std::string(); };

    run.t0 = Clock::now();
    const Material model_tag = space.to_material(space.expand(space.free_paper_initial()));
    space.configure(run.render);
    for (std::size_t v = 0; v < views.size(); ++v) {
        ViewState& vs = views[v];
        vs.rays = std::make_unique<RayScene>(*vs.scene);
        fit_pixels(vs, label(v));
        std::visit([&](const auto& m) { ModelTraits<std::decay_t<decltype(m)>>::warn_about(*vs.scene); }, model_tag);
        // The translucent model's tables take seconds (about 20 s at 1024 x 1024 on two
        // cores, docs/performance.md): say so before the wait.
        if (std::holds_alternative<DipoleMaterial>(model_tag))
            run.say(Progress::Event::note, format("%stabulating the translucent model for %zu pixels and %zu light%s",
                                                  label(v).c_str(), vs.pixels.size(), vs.scene->lights.size(),
                                                  vs.scene->lights.size() == 1 ? "" : "s"),
                    summary);
        vs.cache = std::make_unique<ShadingCache>(*vs.scene, *vs.rays, vs.pixels, model_tag, run.render);
        summary.pixels += vs.pixels.size();
        summary.clipped_pixels += vs.clipped;
    }
    const std::vector<const ShadingCache*> caches = caches_of(views);
    std::vector<const Target*> targets;
    for (const auto& vs : views) targets.push_back(vs.target);
    MultiViewObjective objective(caches, targets, space);
    summary.setup_seconds = seconds_since(run.t0);

    optim::TracedObjective traced(objective);  // every optimiser evaluates through it (trace.csv)
    if (resumed && resumed->ga) {
        traced.restore(resumed->trace, resumed->trace_evaluations, resumed->trace_seconds);
        run.say(Progress::Event::note,
                "resuming " + opt.output_dir + " at generation " + std::to_string(resumed->ga->generation) + " (" +
                    std::to_string(resumed->trace_evaluations) + " evaluations)",
                summary);
    }

    SearchHooks hooks;
    hooks.progress = [&](const Progress& p) {
        bool go = true;
        if (progress) {
            Progress q = p;
            if (p.event == Progress::Event::generation || p.event == Progress::Event::evaluation) {
                q.total_evaluations = traced.evaluations();
                q.best_parameters = [&traced, &space] {
                    std::vector<std::pair<std::string, double>> named;
                    if (const auto b = traced.best()) {
                        const std::vector<double> full = space.expand(b->x);
                        for (std::size_t i = 0; i < full.size(); ++i)
                            named.emplace_back(space.parameters()[i].name, full[i]);
                    }
                    return named;
                };
            }
            go = progress(q);
        }
        if (write && p.event == Progress::Event::generation && opt.progress_every > 0 &&
            p.generation % opt.progress_every == 0)
            write_image((out / progress_name(p.generation)).string(),
                        views_image(caches, space, space.expand(p.ga->best)));
        return go;
    };
    hooks.resume = resumed && resumed->ga ? &*resumed->ga : nullptr;
    hooks.stop = stop;
    if (write)
        hooks.checkpoint = [&](const optim::GaState& st) {
            checkpoint.ga = st;
            checkpoint.trace = traced.improvements();
            checkpoint.trace_evaluations = traced.evaluations();
            checkpoint.trace_seconds = traced.seconds();
            write_checkpoint(opt.output_dir, checkpoint);
        };
    SearchOutcome so = [&] {
        try {
            return run_search(run.plan, objective, traced, space, objective.views(), opt.ga, opt.init, hooks);
        } catch (const optim::InvalidArgument& e) {
            // What a method refused: the settings (--max-evaluations too small for CMA-ES's
            // generations, say), or a resumed state that belongs to another run.
            if (!hooks.resume) throw InputError("--optimizer " + run.plan.name + ": " + e.what());
            throw InputError(opt.output_dir + "/" + kCheckpointFile + ": does not fit this run (" + e.what() +
                             "); start over with --force");
        }
    }();
    optim::GaResult& result = so.result;
    summary.termination = termination_from(result.stop_reason);

    std::unique_ptr<MultiViewObjective> fine_objective;
    std::vector<std::unique_ptr<ShadingCache>> fine_caches;
    if (!summary.interrupted()) fine_caches = refine(run, views, model_tag, result, summary, fine_objective);
    std::vector<const ShadingCache*> final_caches = caches;
    for (std::size_t v = 0; v < fine_caches.size(); ++v) final_caches[v] = fine_caches[v].get();
    MultiViewObjective& final_objective = fine_objective ? *fine_objective : objective;

    // How sure: the linearised covariance at the optimum (fit/uncertainty.h), noise only.
    const double pixel_noise = opt.pixel_noise < 0 ? kEightBitNoise : opt.pixel_noise;
    summary.uncertainty = estimate_uncertainty(final_objective, space, result.best, pixel_noise);
    // Intervals that hold under a stated model error: the profile likelihood (fit/intervals.h).
    // Their refits can meet a point better than where the search ended (its local stage stopped in
    // a flat valley): then, with a local stage and evaluations left, the fit is polished from that
    // point and the uncertainty and the intervals are redone there, once.
    for (int round = 0; opt.profile && !summary.interrupted(); ++round) {
        summary.intervals = estimate_intervals(final_objective, space, final_objective.views(), result.best,
                                               result.best_error, summary.uncertainty, opt.model_error);
        const IntervalReport& iv = *summary.intervals;
        run.say(Progress::Event::note,
                format("profile intervals (model error %.3g): %zu evaluations, %.2f s", iv.model_error, iv.evaluations,
                       iv.seconds),
                summary);
        if (!(iv.lowest_error < result.best_error * (1 - 1e-3))) break;
        const std::size_t n = result.best.size(), left = run.plan.local_budget(result.evaluations);
        const char* why = round > 0         ? "even after a polish from the profiles' lowest point"
                          : !run.plan.local ? "(an --optimizer with a local stage, such as ga+bobyqa, polishes from it)"
                          : left < 2 * n + 2 ? "(no evaluations left to polish from it: raise --max-evaluations)"
                                             : nullptr;
        if (why) {
            run.say(Progress::Event::warning,
                    format("the profiles met an error of %.6e, below the fit's %.6e: the search stopped short of the "
                           "minimum %s",
                           iv.lowest_error, result.best_error, why),
                    summary);
            break;
        }
        // A polish with the plan's local method: the point is already close.
        const optim::LocalOptions lo{.method = *run.plan.local,
                                     .max_evaluations = left,
                                     .initial_step = 0.01,
                                     .x_tolerance = run.plan.local_tolerance};
        final_objective.set_parallel_pixels(true);
        // Through the trace when the search's objective is the final one (trace.csv keeps counting).
        const optim::Objective& polished = fine_objective ? static_cast<const optim::Objective&>(final_objective)
                                                          : static_cast<const optim::Objective&>(traced);
        const optim::LocalResult lr = refine_local(polished, space.free_bounds(), iv.lowest_x, lo);
        final_objective.set_parallel_pixels(false);
        run.say(Progress::Event::note,
                format("the profiles met an error of %.6e, below the search's %.6e: polished from that point "
                       "(%s, %zu evaluations, %s): %.6e",
                       iv.lowest_error, result.best_error, optim::local_method_name(lo.method), lr.evaluations,
                       lr.stop_reason.c_str(), lr.best_error),
                summary);
        result.evaluations += lr.evaluations;
        result.seconds += lr.seconds;
        summary.profile_polish = ProfilePolish{.start_error = result.best_error,
                                               .profile_error = iv.lowest_error,
                                               .evaluations = lr.evaluations,
                                               .final_error = std::min(lr.best_error, result.best_error),
                                               .stop_reason = lr.stop_reason};
        if (lr.best_error < result.best_error) {
            result.best = lr.best;
            result.best_error = lr.best_error;
        }
        summary.uncertainty = estimate_uncertainty(final_objective, space, result.best, pixel_noise);
    }

    summary.space = space;
    summary.best = space.expand(result.best);
    summary.material = space.to_material(summary.best);
    summary.final_error = result.best_error;
    summary.evaluations = result.evaluations;
    summary.generations = result.generations;
    summary.seconds = result.seconds;
    for (std::size_t v = 0; v < views.size(); ++v) {
        const ViewState& vs = views[v];
        summary.cache_bytes = std::max({summary.cache_bytes, caches[v]->bytes(), final_caches[v]->bytes()});
        summary.views.push_back(ViewSummary{.scene_file = vs.scene_file,
                                            .target_file = vs.target->file,
                                            .mask_file = vs.mask_file,
                                            .pixels = vs.pixels.size(),
                                            .clipped_pixels = vs.clipped,
                                            .weight = final_objective.views()[v].weight,
                                            .error = final_objective.view_objective(v)(result.best),
                                            .cache_bytes = std::max(caches[v]->bytes(), final_caches[v]->bytes())});
    }
    summary.peak_rss_mib = peak_rss_mib();
    summary.evolution_runs = so.evolution_runs;
    summary.polish = so.polish;
    summary.history = result.history;
    summary.trace = traced.improvements();

    if (write) write_outputs(summary, caches, final_caches, opt, checkpoint);
    return summary;
}

}  // namespace matfit::fitting
