#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <tuple>

#include "checkpoint.h"
#include "commands.h"
#include "interrupt.h"
#include "search.h"
#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/image.h"
#include "matfit/core/parallel.h"
#include "matfit/fit/objective.h"
#include "matfit/fit/parameter_space.h"
#include "matfit/fit/phong_linear.h"
#include "matfit/fit/uncertainty.h"
#include "matfit/optim/evolution.h"
#include "matfit/optim/local.h"
#include "matfit/optim/scalar.h"
#include "matfit/optim/trace.h"
#include "matfit/render/dipole.h"
#include "matfit/render/material_io.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"

namespace matfit::app {
namespace {

std::string progress_name(int generation) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "gen_%03d.png", generation);
    return buf;
}

// --components "multiple,single" and --entry-transmission, as the material file's fields.
DipoleMaterial dipole_components(const std::string& list, const std::string& entry) {
    DipoleMaterial m;
    if (!list.empty()) {
        std::vector<std::string> names;
        std::stringstream ss(list);
        for (std::string c; std::getline(ss, c, ',');) names.push_back(c);
        if (const std::string err = set_dipole_components(m, names); !err.empty()) throw InputError("--components: " + err);
    }
    if (!entry.empty() && entry != "fresnel" && entry != "diffuse")
        throw InputError("--entry-transmission: '" + entry + "': expected 'fresnel' or 'diffuse'");
    m.diffuse_entry = entry == "diffuse";
    return m;
}

// The process's peak resident set so far (getrusage: kilobytes on Linux).
double peak_rss_mib() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) / 1024.0;
}

}  // namespace

int run_fit(const FitArgs& args, FitOutcome* outcome) {
    ThreadLimit limit(args.threads);
    // Validate every flag before any work.
    if (const std::string err = args.ga.validate(); !err.empty()) throw InputError("--" + err);
    if (args.init != "paper" && args.init != "random")
        throw InputError("--init: '" + args.init + "': expected 'paper' or 'random'");
    if (args.spp < 1) throw InputError("--spp: expected at least 1 sample per pixel");
    if (!(args.pixel_noise < 0 || (args.pixel_noise <= 1 && std::isfinite(args.pixel_noise))))
        throw InputError("--pixel-noise: expected a standard deviation in [0, 1] (display units)");
    SearchPlan plan = plan_search(args.optimizer, args.model, args.max_evaluations);
    ParameterSpace space = ParameterSpace::for_model(args.model);
    if (args.model == "dipole") {
        space = ParameterSpace::dipole(dipole_components(args.components, args.entry_transmission));
    } else if (!args.components.empty() || !args.entry_transmission.empty()) {
        throw InputError(std::string(args.components.empty() ? "--entry-transmission" : "--components") +
                         ": only the dipole model has components (use --model dipole)");
    }
    if (args.fit_exposure) space.add_exposure();
    for (const auto& f : args.fixes) space.fix(f);
    if (space.free_indices().empty()) throw InputError("--fix: every parameter is fixed; nothing to fit");
    check_search(plan, space);
    std::vector<double> truth;
    if (!args.truth.empty()) truth = space.from_material(load_material(args.truth));

    const Scene scene = load_scene(args.scene);
    warn_normal_maps(scene);
    const Target target = load_target(args.target, scene.camera, args.target_encoding);
    std::vector<std::uint8_t> mask;
    if (!args.mask.empty()) mask = read_mask(args.mask, scene.camera.width, scene.camera.height);

    // An OUTDIR that holds a fit is continued (--resume) or overwritten (--force), never silently.
    const std::filesystem::path out(args.outdir);
    std::optional<Checkpoint> resumed;
    if (args.resume) {
        resumed = read_checkpoint(args.outdir);
    } else if (!args.force && (std::filesystem::exists(out / "result.json") || std::filesystem::exists(out / kCheckpointFile))) {
        throw InputError(args.outdir + ": holds a fit already (" +
                         (std::filesystem::exists(out / "result.json") ? "result.json" : kCheckpointFile) +
                         "); matfit fit --resume " + args.outdir + " continues it, --force starts over");
    }
    std::filesystem::create_directories(args.outdir);
    Checkpoint checkpoint;
    checkpoint.args = args.argv;
    checkpoint.cwd = std::filesystem::current_path().string();
    if (!resumed) write_checkpoint(args.outdir, checkpoint);  // resumable from the start (methods without generations)
    const InterruptGuard interrupt;
    const auto t0 = std::chrono::steady_clock::now();
    const RayScene rays(scene);
    const std::vector<std::uint32_t> visible = visible_pixels(scene, rays);
    // Clipped target pixels (integer images at >= 99% of full scale) say nothing about the
    // material beyond "bright": left out unless --keep-clipped.
    const std::vector<std::uint32_t> pixels =
        objective_pixels(visible, mask, args.keep_clipped ? std::span<const std::uint8_t>{} : target.clipped);
    std::size_t clipped = 0;  // object pixels (inside the mask) the target clips
    for (std::uint32_t p : visible) clipped += !target.clipped.empty() && target.clipped[p] && (mask.empty() || mask[p]);
    if (pixels.empty())
        throw InputError(args.scene + ": the object covers no pixel of the camera" +
                         std::string(mask.empty() ? "" : " inside the mask"));
    const Material model_tag = space.to_material(space.expand(space.free_paper_initial()));
    RenderOptions render_options{.samples_per_pixel = args.spp};
    apply_dipole_args(args.dipole, render_options);
    if (space.model() == "dipole") {
        warn_open_meshes(scene);
        std::tie(render_options.dipole_cache.eta_min, render_options.dipole_cache.eta_max) = space.range("eta");
    }
    const ShadingCache cache(scene, rays, pixels, model_tag, render_options);
    ImageObjective objective(cache, space, target);
    const double setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    optim::TracedObjective traced(objective);  // every optimiser evaluates through it (trace.csv)
    if (resumed && resumed->ga) {
        traced.restore(resumed->trace, resumed->trace_evaluations, resumed->trace_seconds);
        if (!args.quiet)
            std::fprintf(stderr, "resuming %s at generation %d (%zu evaluations)\n", args.outdir.c_str(),
                         resumed->ga->generation, resumed->trace_evaluations);
    }

    const auto& params = space.parameters();
    const int total = args.ga.generations;
    // The render of a full parameter vector as the objective sees it (times --fit-exposure's scale).
    auto image_of = [&](const ShadingCache& c, const std::vector<double>& full) {
        Image img = c.image(space.to_material(full));
        for (float& v : img.pixels) v = static_cast<float>(v * space.exposure(full));
        return img;
    };
    auto write_progress = [&](const optim::GaGeneration& g) {
        write_image((std::filesystem::path(args.outdir) / progress_name(g.generation)).string(),
                    image_of(cache, space.expand(g.best)));
    };
    auto callback = [&](const optim::GaGeneration& g) {
        if (!args.quiet) {
            const double per_gen = g.generation > 0 ? g.seconds / g.generation : 0;
            std::fprintf(stderr, "generation %d/%d  best %.6e  mean %.6e  elapsed %.2fs  remaining %.2fs\n",
                         g.generation, total, g.best_error, g.mean_error, g.seconds,
                         per_gen * (total - g.generation));
        }
        if (args.progress_every > 0 && g.generation % args.progress_every == 0) write_progress(g);
        return true;
    };
    SearchHooks hooks;
    hooks.on_generation = callback;
    hooks.stop = &InterruptGuard::requested();
    hooks.resume = resumed && resumed->ga ? &*resumed->ga : nullptr;
    hooks.checkpoint = [&](const optim::GaState& st) {
        checkpoint.ga = st;
        checkpoint.trace = traced.improvements();
        checkpoint.trace_evaluations = traced.evaluations();
        checkpoint.trace_seconds = traced.seconds();
        write_checkpoint(args.outdir, checkpoint);
    };
    SearchOutcome so = [&] {
        try {
            return run_search(plan, objective, traced, space, cache, target, args.ga, args.init, args.quiet, hooks);
        } catch (const std::invalid_argument& e) {
            if (!hooks.resume) throw;
            throw InputError(args.outdir + "/" + kCheckpointFile + ": does not fit this run (" + e.what() +
                             "); start over with --force");
        }
    }();
    const bool stopped = so.result.stop_reason == "interrupted";
    optim::GaResult& result = so.result;
    const auto& polish = so.polish;
    const auto& local = plan.local;
    const int evolution_runs = so.evolution_runs;
    const std::size_t max_evals = plan.max_evaluations;
    const std::string& optimizer = plan.name;

    // One point spacing serves every candidate (--max-spacing, 1 mm): a medium whose diffusion
    // length is shorter needs finer points (docs/models.md). When the result asks for a spacing
    // well below the one used, the tables are rebuilt at that spacing and BOBYQA polishes the
    // result on them with what is left of the budget (plans with a local stage only: --optimizer ga
    // stays the paper's GA exactly).
    std::unique_ptr<ShadingCache> fine_cache;
    std::unique_ptr<ImageObjective> fine_objective;
    const ShadingCache* final_cache = &cache;
    ImageObjective* final_objective = &objective;
    Json refinement;
    if (space.model() == "dipole" && render_options.dipole.spacing_mm <= 0 && plan.local && !stopped) {  // a plan with a local stage
        const auto found = std::get<DipoleMaterial>(space.to_material(space.expand(result.best)));
        const double want_mm = dipole_spacing(found, 1.0, render_options.dipole);  // unit 1: millimetres
        const std::size_t n = result.best.size();
        const std::size_t left = max_evals > 0 ? (max_evals > result.evaluations ? max_evals - result.evaluations : 0) : 1000;
        if (want_mm < 0.67 * render_options.dipole.max_spacing_mm && left >= 2 * n + 2) {
            const auto t_fine = std::chrono::steady_clock::now();
            RenderOptions fine = render_options;
            fine.dipole.spacing_mm = want_mm;
            fine_cache = std::make_unique<ShadingCache>(scene, rays, pixels, model_tag, fine);
            fine_objective = std::make_unique<ImageObjective>(*fine_cache, space, target);
            fine_objective->set_parallel_pixels(true);
            const double fine_setup_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_fine).count();
            optim::LocalOptions lo;
            lo.max_evaluations = left;
            lo.initial_step = 0.01;  // a polish: the result is already close
            const optim::LocalResult lr = refine_local(*fine_objective, space.free_bounds(), result.best, lo);
            result.best = lr.best;
            result.best_error = lr.best_error;
            result.evaluations += lr.evaluations;
            result.seconds += lr.seconds;
            final_cache = fine_cache.get();
            final_objective = fine_objective.get();
            refinement = {{"spacing_mm", want_mm}, {"setup_seconds", fine_setup_s}, {"evaluations", lr.evaluations},
                          {"start_error", lr.start_error}, {"final_error", lr.best_error}, {"stop_reason", lr.stop_reason}};
            if (!args.quiet)
                std::fprintf(stderr, "refined: point spacing %.3g mm (%.2fs set-up), bobyqa %zu evaluations, error %.6e -> %.6e\n",
                             want_mm, fine_setup_s, lr.evaluations, lr.start_error, lr.best_error);
        } else if (want_mm < 0.67 * render_options.dipole.max_spacing_mm) {
            std::fprintf(stderr,
                         "matfit: warning: the fitted medium wants a point spacing of %.3g mm but the fit used %.3g mm and "
                         "no evaluations are left to refine it (raise --max-evaluations or lower --max-spacing)\n",
                         want_mm, render_options.dipole.max_spacing_mm);
        }
    }

    // How sure: the linearised covariance at the optimum (fit/uncertainty.h).
    const UncertaintyReport unc =
        estimate_uncertainty(*final_objective, space, result.best, args.pixel_noise < 0 ? kEightBitNoise : args.pixel_noise);

    // Outputs.
    const std::vector<double> best = space.expand(result.best);
    const Material fitted = space.to_material(best);
    write_material((out / "material.json").string(), fitted);
    write_image((out / "best.png").string(), image_of(*final_cache, best));
    if (args.progress_every > 0 && !result.history.empty() && result.generations % args.progress_every != 0)
        write_progress(result.history.back());
    if (args.strip) {
        // Figure 2: the target as the objective sees it, then tools/strip.py lays out the row.
        write_image((out / "target.png").string(), target.linear_image());
        std::fflush(stdout);
        run_tool("--strip", "strip.py", args.outdir);
    }

    std::ostringstream csv;
    csv << "generation,evaluations,seconds,best_error,mean_error";
    for (const auto& p : params) csv << "," << p.name;
    csv << "\n";
    for (const auto& g : result.history) {
        csv << g.generation << "," << g.evaluations << "," << fmt(g.seconds) << "," << fmt(g.best_error) << ","
            << fmt(g.mean_error);
        for (double v : space.expand(g.best)) csv << "," << fmt(v);
        csv << "\n";
    }
    write_text_atomic((out / "history.csv").string(), csv.str());
    {
        std::ostringstream tr;  // every improvement of the best so far, whatever the method
        tr << "evaluation,seconds,error";
        for (const auto& p : params) tr << "," << p.name;
        tr << "\n";
        for (const auto& e : traced.improvements()) {
            tr << e.evaluation << "," << fmt(e.seconds) << "," << fmt(e.error);
            for (double v : space.expand(e.x)) tr << "," << fmt(v);
            tr << "\n";
        }
        write_text_atomic((out / "trace.csv").string(), tr.str());
    }

    Json res;
    res["model"] = space.model();
    res["material"] = material_to_json(fitted);
    res["unused"] = Json::array();
    for (std::size_t i = 0; i < params.size(); ++i) {
        res["parameters"][params[i].name] = best[i];
        if (space.is_unused(i)) res["unused"].push_back(params[i].name);
        else if (space.is_fixed(i)) res["fixed"][params[i].name] = best[i];
    }
    if (const std::size_t bytes = std::max(cache.dipole_bytes(), final_cache->dipole_bytes())) res["cache_mib"] = static_cast<double>(bytes) / (1 << 20);
    res["peak_rss_mib"] = peak_rss_mib();
    res["final_error"] = result.best_error;
    res["evaluations"] = result.evaluations;
    res["generations"] = result.generations;
    res["stop_reason"] = result.stop_reason;
    res["seconds"] = result.seconds;
    res["setup_seconds"] = setup_s;
    res["pixels"] = pixels.size();
    res["scene"] = args.scene;
    res["target"] = args.target;
    res["target_range"] = target.ldr ? "ldr" : "hdr";
    res["target_encoding"] = target.encoded() ? "srgb" : "linear";
    res["clipped_pixels"] = clipped;  // object pixels of the target at >= 99% of full scale
    res["clipped_pixels_used"] = args.keep_clipped;
    if (!args.mask.empty()) res["mask"] = args.mask;
    res["samples_per_pixel"] = args.spp;
    res["threads"] = args.threads > 0 ? args.threads : hardware_threads();
    res["optimizer"] = {{"method", optimizer},
                        {"requested", args.optimizer},
                        {"max_evaluations", max_evals},
                        {"init", args.init},
                        {"population", args.ga.population},
                        {"generations", args.ga.generations},
                        {"replacement", args.ga.replacement},
                        {"crossover", args.ga.crossover},
                        {"mutation", args.ga.mutation},
                        {"mutation_range", args.ga.mutation_range},
                        {"target_error", args.ga.target_error},
                        {"time_limit_s", args.ga.time_limit_s},
                        {"seed", args.ga.seed}};
    if (evolution_runs > 0) res["optimizer"]["runs"] = evolution_runs;
    if (!refinement.is_null()) res["optimizer"]["refinement"] = refinement;
    if (polish)
        res["optimizer"]["local"] = {{"method", optim::local_method_name(*local)},
                                     {"evaluations", polish->evaluations},
                                     {"start_error", polish->start_error},
                                     {"final_error", polish->best_error},
                                     {"stop_reason", polish->stop_reason},
                                     {"seconds", polish->seconds}};
    {
        Json& u = res["uncertainty"];
        u["noise_model"] = "independent Gaussian noise per display channel (R'G'B'), linearised least squares";
        u["pixel_sigma"] = unc.pixel_sigma;
        u["residual_sigma"] = unc.residual_sigma;
        u["evaluations"] = unc.evaluations;
        u["unconstrained"] = Json::array();
        for (const auto& p : unc.parameters) {
            Json& q = u["parameters"][p.name];
            q["sigma"] = p.sigma ? Json(*p.sigma) : Json(nullptr);
            q["relative"] = p.relative ? Json(*p.relative) : Json(nullptr);
            q["constrained"] = p.constrained;
            if (!p.correlated_with.empty()) {
                q["correlated_with"] = p.correlated_with;
                q["correlation"] = p.correlation;
            }
            if (!p.constrained) u["unconstrained"].push_back(p.name);
        }
    }
    double pct_sum = 0;
    int pct_n = 0;
    if (!truth.empty()) {
        for (std::size_t i = 0; i < params.size(); ++i) {
            if (space.is_unused(i)) continue;
            res["truth"][params[i].name] = truth[i];
            if (truth[i] != 0) {
                const double pct = 100.0 * std::abs(best[i] - truth[i]) / std::abs(truth[i]);
                res["percent_error"][params[i].name] = pct;
                if (!space.is_fixed(i)) { pct_sum += pct; ++pct_n; }
            } else {
                res["percent_error"][params[i].name] = nullptr;  // undefined for a zero truth
                res["absolute_error"][params[i].name] = std::abs(best[i]);
            }
        }
        if (pct_n) res["mean_percent_error"] = pct_sum / pct_n;
    }
    write_text_atomic((out / "result.json").string(), res.dump(2) + "\n");

    if (outcome) {
        outcome->names.clear();
        outcome->searched.clear();
        for (std::size_t i = 0; i < params.size(); ++i) {
            outcome->names.push_back(params[i].name);
            outcome->searched.push_back(!space.is_fixed(i));
        }
        outcome->best.clear();
        for (const auto& g : result.history) outcome->best.push_back(space.expand(g.best));
        outcome->truth = truth;
        outcome->final = best;
    }

    // Summary table on stdout.
    std::printf("%-9s %12s", "param", "fit");
    if (!truth.empty()) std::printf(" %12s %10s", "truth", "error %");
    std::printf("\n");
    for (std::size_t i = 0; i < params.size(); ++i) {
        if (space.is_unused(i)) {
            std::printf("%-9s %12s\n", params[i].name.c_str(), "unused");
            continue;
        }
        std::printf("%-9s %12.6g", params[i].name.c_str(), best[i]);
        if (!truth.empty()) {
            std::printf(" %12.6g", truth[i]);
            if (space.is_fixed(i)) std::printf(" %10s", "fixed");
            else if (truth[i] != 0) std::printf(" %10.3f", 100.0 * std::abs(best[i] - truth[i]) / std::abs(truth[i]));
            else std::printf(" %10s", "n/a");
        }
        std::printf("\n");
    }
    std::printf("image error %.6e after %zu evaluations, %d generations (%s), %.2f s (+%.2f s set-up), %zu pixels\n",
                result.best_error, result.evaluations, result.generations, result.stop_reason.c_str(), result.seconds,
                setup_s, pixels.size());
    std::string loose;
    for (const auto& p : unc.parameters)
        if (!p.constrained) loose += (loose.empty() ? "" : ", ") + p.name;
    if (!loose.empty())
        std::printf("barely constrained by this image (see uncertainty in result.json): %s\n", loose.c_str());
    std::printf("wrote %s/{material.json,result.json,history.csv,trace.csv,best.png%s}\n", args.outdir.c_str(),
                args.strip ? ",target.png,strip.png" : "");
    if (stopped) {
        std::fprintf(stderr, "matfit: interrupted (signal %d): wrote the best so far; matfit fit --resume %s continues\n",
                     InterruptGuard::signal_number(), args.outdir.c_str());
        return kInterruptedExit;
    }
    checkpoint.finished = true;
    write_checkpoint(args.outdir, checkpoint);
    return 0;
}

}  // namespace matfit::app
