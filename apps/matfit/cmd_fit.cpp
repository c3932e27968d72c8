// matfit fit: the flags into fitting::FitOptions, the scene and the target loaded, the library's
// fit run (fitting/fit.h), its progress and summary printed.
#include <cstdio>
#include <deque>
#include <filesystem>
#include <sstream>

#include "commands.h"
#include "matfit/fitting/report.h"
#include "interrupt.h"
#include "matfit/core/error.h"
#include "matfit/core/image.h"
#include "matfit/fit/objective.h"
#include "matfit/fitting/capture.h"
#include "matfit/render/material_io.h"
#include "matfit/scene/scene_io.h"

namespace matfit::app {

std::vector<fitting::CaptureView> collect_views(const std::string& command, const std::string& scene,
                                                const std::string& target,
                                                const std::vector<std::pair<std::string, std::string>>& views,
                                                const std::string& capture, const std::string& mask) {
    std::vector<fitting::CaptureView> list;
    if (scene.empty() != target.empty())
        throw InputError(command + ": give SCENE and TARGET together (or the views with --view SCENE TARGET / --capture)");
    if (!scene.empty()) list.push_back({scene, target, "", mask, std::nullopt});
    for (const auto& [s, t] : views) list.push_back({s, t, "", mask, std::nullopt});
    if (!capture.empty())
        for (auto v : fitting::read_capture(capture).views) {
            if (v.mask.empty()) v.mask = mask;
            list.push_back(v);
        }
    if (list.empty())
        throw InputError(command + ": no view: give SCENE TARGET, --view SCENE TARGET or --capture FILE");
    return list;
}

int run_fit(const FitArgs& args, fitting::FitSummary* summary_out) {
    fitting::FitOptions options = args.options;
    options.model = fitting::fit_model(args.model, args.components, args.entry_transmission);
    options.init = fitting::parse_init(args.init);
    for (const std::string& name : args.exports) parse_export_format("--export", name);  // before any work
    fitting::check_options(options);  // every flag before any work
    std::optional<Material> truth;
    if (!args.truth.empty()) truth = load_material(args.truth);

    const std::vector<fitting::CaptureView> list =
        collect_views("fit", args.scene, args.target, args.views, args.capture, args.mask);
    std::deque<Scene> scenes;  // stable addresses for the views
    std::deque<Target> targets;
    std::vector<std::vector<std::uint8_t>> masks;
    for (std::size_t v = 0; v < list.size(); ++v) {
        const fitting::CaptureView& cv = list[v];
        scenes.push_back(load_scene(cv.scene));
        warn_normal_maps(scenes.back());
        const std::string encoding = cv.target_encoding.empty() ? args.target_encoding : cv.target_encoding;
        try {
            targets.push_back(load_target(cv.target, scenes.back().camera, encoding));
        } catch (const InputError& e) {
            if (list.size() == 1) throw;
            throw InputError("view " + std::to_string(v + 1) + " (" + cv.scene + "): " + e.what());
        }
        const Camera& cam = scenes.back().camera;
        masks.push_back(cv.mask.empty() ? std::vector<std::uint8_t>() : read_mask(cv.mask, cam.width, cam.height));
    }
    const Scene& scene = scenes.front();
    const Target& target = targets.front();
    fitting::FitInputs inputs{.scene = scene,
                              .target = target,
                              .scene_file = list[0].scene,
                              .mask = masks[0],
                              .mask_file = list[0].mask,
                              .truth = truth,
                              .keep_clipped = list[0].keep_clipped};
    for (std::size_t v = 1; v < list.size(); ++v)
        inputs.more_views.push_back({.scene = &scenes[v],
                                     .target = &targets[v],
                                     .scene_file = list[v].scene,
                                     .mask = masks[v],
                                     .mask_file = list[v].mask,
                                     .keep_clipped = list[v].keep_clipped});

    const int generations = options.ga.generations;
    auto progress = [&](const fitting::Progress& p) {
        using Event = fitting::Progress::Event;
        if (p.event == Event::warning) std::fprintf(stderr, "matfit: warning: %s\n", p.summary.c_str());
        if (args.quiet) return true;
        if (p.event == Event::generation) {
            const double per_gen = p.generation > 0 ? p.seconds / p.generation : 0;
            std::fprintf(stderr, "generation %d/%d  best %.6e  mean %.6e  elapsed %.2fs  remaining %.2fs\n",
                         p.generation, generations, p.best_error, p.mean_error, p.seconds,
                         per_gen * (generations - p.generation));
        } else if (p.event == Event::stage || p.event == Event::note) {
            std::fprintf(stderr, "%s\n", p.summary.c_str());
        }
        return true;
    };
    const InterruptGuard interrupt;
    const fitting::FitSummary summary = fitting::fit(inputs, options, progress, &InterruptGuard::requested());

    if (args.strip) {
        // Figure 2: the target as the objective sees it, then tools/strip.py lays out the row.
        write_image((std::filesystem::path(options.output_dir) / "target.png").string(), target.linear_image());
        std::fflush(stdout);
        run_tool("--strip", "strip.py", options.output_dir);
    }
    std::printf("%s", summary.brief_report().c_str());
    std::printf("wrote %s/{material.json,result.json,history.csv,trace.csv,best.png%s}\n", options.output_dir.c_str(),
                args.strip ? ",target.png,strip.png" : "");
    if (summary_out) *summary_out = summary;
    if (!summary.interrupted() && args.report)
        std::printf("wrote %s\n", fitting::write_fit_report(options.output_dir).c_str());
    if (!summary.interrupted() && !args.exports.empty()) {
        // The fitted material under the first view's scene, with the fitted ambient and exposure.
        Scene export_scene = scene;
        if (const auto ambient = summary.space.ambient(summary.best)) export_scene.ambient = *ambient;
        export_scene.exposure *= summary.space.exposure(summary.best);
        for (const std::string& name : args.exports) {
            export_and_report(summary.material, parse_export_format("--export", name), &export_scene,
                              (std::filesystem::path(options.output_dir) / name).string(), {.overwrite = true});
        }
    }
    if (summary.interrupted()) {
        std::fprintf(stderr,
                     "matfit: interrupted (signal %d): wrote the best so far; matfit fit --resume %s continues\n",
                     InterruptGuard::signal_number(), options.output_dir.c_str());
        return kInterruptedExit;
    }
    return 0;
}

}  // namespace matfit::app
