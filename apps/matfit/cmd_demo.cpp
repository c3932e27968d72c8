#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/parallel.h"
#include "matfit/fit/objective.h"
#include "matfit/fitting/fit.h"
#include "matfit/fitting/report.h"
#include "matfit/render/material_io.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"

#ifndef MATFIT_SCENES_DIR
#define MATFIT_SCENES_DIR "scenes"
#endif

namespace matfit::app {
namespace {

// Used when the shipped bunny scene cannot be found (e.g. the binary was moved away from the repo).
constexpr const char* kSphereScene = R"({
  "camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "up": [0, 1, 0],
             "fov_y_deg": 35, "width": 256, "height": 256},
  "lights": [{"type": "point", "position": [3, 3, 4], "intensity": [20, 20, 20]},
             {"type": "point", "position": [-4, 1, 2], "intensity": [8, 8, 8]}],
  "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]
})";

// The translucent fallback: a 40 mm sphere lit from the front and from behind.
constexpr const char* kTranslucentSphereScene = R"({
  "camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "up": [0, 1, 0],
             "fov_y_deg": 35, "width": 128, "height": 128},
  "lights": [{"type": "point", "position": [3, 3, 4], "intensity": [6, 6, 6]},
             {"type": "point", "position": [0.5, 1, -3], "intensity": [6, 6, 6]}],
  "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}],
  "unit_mm": 20
})";

// The paper's Table 3 (marble): the truth and its final percent errors after 50 generations.
struct Table3Row {
    const char* name;
    double paper_error;
};
constexpr Table3Row kTable3[] = {{"eta", 9.7},         {"g", 0.3},           {"b_deg", 7.6},
                                 {"sigma_s_r", 5.1},   {"sigma_s_g", 2.9},   {"sigma_s_b", 3.0},
                                 {"sigma_a_r", 226.2}, {"sigma_a_g", 123.4}, {"sigma_a_b", 2.1}};

std::string scene_or_fallback(const std::string& name, const std::string& fallback_json,
                              const std::filesystem::path& out) {
    const std::filesystem::path p = std::filesystem::path(MATFIT_SCENES_DIR) / "bunny" / name;
    if (std::filesystem::exists(p)) return p.string();
    const std::string path = (out / "sphere_scene.json").string();
    write_text_atomic(path, fallback_json);
    std::fprintf(stderr, "matfit demo: %s not found; using a built-in sphere scene\n", p.string().c_str());
    return path;
}

// Renders the truth to target.exr/.png, then fits it back with the library (the paper's GA
// settings) into OUT/fit, and prints the fit's table.
fitting::FitSummary render_and_fit(const DemoArgs& args, const std::filesystem::path& out,
                                   const std::string& scene_path, const Material& truth,
                                   const std::string& optimizer = "", const std::string& folder = "fit",
                                   bool print = true) {
    write_material((out / "truth.json").string(), truth);
    const Scene scene = load_scene(scene_path);
    const RayScene rays(scene);
    const Image target_image = render(scene, rays, truth);
    const std::string target_path = (out / "target.exr").string();
    write_image(target_path, target_image);
    write_image((out / "target.png").string(), target_image);
    const Target target = load_target(target_path, scene.camera);
    fitting::FitOptions options;
    options.model = truth;  // the model, and the truth's settings (the dipole's components)
    options.ga.seed = args.seed;
    options.threads = args.threads;
    options.output_dir = (out / folder).string();
    options.overwrite = true;  // the demo's own folder: each run replaces the last
    options.profile = args.profile;
    // The paper's GA (then BOBYQA for the translucent Table 3); plastic: its default (varpro+bobyqa).
    options.optimizer = !optimizer.empty()                              ? optimizer
                        : std::holds_alternative<DipoleMaterial>(truth)    ? "ga+bobyqa"
                        : std::holds_alternative<PlasticMaterial>(truth) ? "auto"
                                                                         : "ga";
    if (options.optimizer == "ga") options.profile = false;  // the paper's GA is shown for comparison only
    const fitting::FitSummary summary =
        fitting::fit({.scene = scene, .target = target, .scene_file = scene_path, .truth = truth}, options);
    if (print) std::printf("%s", summary.brief_report().c_str());
    std::printf("wrote %s/{material.json,result.json,history.csv,trace.csv,best.png}\n", options.output_dir.c_str());
    return summary;
}

int run_dipole_demo(const DemoArgs& args, const std::filesystem::path& out) {
    const std::string scene_path = scene_or_fallback("translucent.json", kTranslucentSphereScene, out);
    DipoleMaterial truth;  // the paper's Table 3 marble
    truth.eta = 1.5;
    truth.g = 0.5;
    truth.sigma_s = {2.19, 2.62, 3.0};
    truth.sigma_a = {0.0021, 0.0041, 0.0071};
    truth.highlight_angle_deg = 20;
    std::printf(
        "matfit demo --model dipole: scene %s, the paper's Table 3 marble (eta 1.5, g 0.5, sigma_s "
        "[2.19 2.62 3.0], sigma_a [0.0021 0.0041 0.0071] per mm, b 20 deg)\n",
        scene_path.c_str());
    std::printf(
        "fitting 9 parameters with the paper's GA (40 individuals, 50 generations, probabilities 0.8, "
        "Table 2 start), then BOBYQA (NLopt) from its best...\n");
    std::fflush(stdout);
    const fitting::FitSummary fo = render_and_fit(args, out, scene_path, truth);
    // The paper's Table 3: the best individual's parameters as the generations go by.
    std::printf(
        "\nTable 3 (this run): the GA's best by generation, its percent error, then after BOBYQA; "
        "last column: the paper's percent error after its 50 generations\n");
    std::printf("%-10s %9s %9s", "parameter", "truth", "initial");
    const int last = static_cast<int>(fo.history.size()) - 1;
    std::vector<int> gens;
    for (int g = 10; g <= last; g += 10) gens.push_back(g);
    if (gens.empty() || gens.back() != last) gens.push_back(last);
    for (int g : gens) std::printf("   gen %-4d", g);
    std::printf(" %8s %10s %8s %8s\n", "GA %", "+bobyqa", "final %", "paper %");
    auto pct = [](double fit, double want) { return fitting::percent_error(fit, want).value_or(NAN); };
    auto best_at = [&](int g) { return fo.space.expand(fo.history[static_cast<std::size_t>(g)].best); };
    for (const auto& row : kTable3) {
        const int k = fo.space.index_of(row.name);
        if (k < 0) continue;
        const std::size_t i = static_cast<std::size_t>(k);
        std::printf("%-10s %9.4g %9.4g", row.name, fo.truth[i], best_at(0)[i]);
        for (int g : gens) std::printf(" %10.5g", best_at(g)[i]);
        std::printf(" %8.1f %10.5g %8.2f %8.1f\n", pct(best_at(last)[i], fo.truth[i]), fo.best[i],
                    pct(fo.best[i], fo.truth[i]), row.paper_error);
    }
    std::printf("images: %s (target), %s/best.png (fit), %s/gen_*.png (every 10 generations)\n",
                (out / "target.png").string().c_str(), (out / "fit").string().c_str(), (out / "fit").string().c_str());
    std::printf("report: %s (open it in a browser)\n", fitting::write_fit_report((out / "fit").string()).c_str());
    return 0;
}

}  // namespace

int run_demo(const DemoArgs& args) {
    if (args.model != "phong" && args.model != "dipole" && args.model != "plastic")
        throw InputError("--model: '" + args.model + "': expected 'phong', 'dipole' or 'plastic'");
    ThreadLimit limit(args.threads);
    std::filesystem::create_directories(args.outdir);
    const std::filesystem::path out(args.outdir);
    if (args.model == "dipole") return run_dipole_demo(args, out);
    if (args.model == "plastic") {
        const std::string scene_path = scene_or_fallback("scene.json", kSphereScene, out);
        const PlasticMaterial truth{.kd = {0.6, 0.35, 0.2}, .alpha = 0.08, .eta = 1.5, .ks = 1};
        std::printf(
            "matfit demo --model plastic: scene %s, truth kd=[0.6, 0.35, 0.2] alpha=0.08 eta=1.5 ks=1, target %s\n",
            scene_path.c_str(), (out / "target.exr").string().c_str());
        std::printf("fitting with variable projection (kd, ks solved; alpha, eta searched), then BOBYQA...\n");
        std::fflush(stdout);
        render_and_fit(args, out, scene_path, truth);
        std::printf("images: %s (target), %s/best.png (fit)\n", (out / "target.png").string().c_str(),
                    (out / "fit").string().c_str());
        std::printf("report: %s (open it in a browser)\n", fitting::write_fit_report((out / "fit").string()).c_str());
        return 0;
    }

    const std::string scene_path = scene_or_fallback("scene.json", kSphereScene, out);
    const PhongMaterial truth{.kd = {0.7, 0.4, 0.2}, .ks = 0.3, .highlight_angle_deg = 15};
    std::printf("matfit demo: scene %s, truth kd=[0.7, 0.4, 0.2] ks=0.3 b=15 deg, target %s\n", scene_path.c_str(),
                (out / "target.exr").string().c_str());
    std::printf("fitting with the paper's GA (40 individuals, 50 generations, probabilities 0.8, Table 2 start), "
                "then with matfit's default (auto)...\n");
    std::fflush(stdout);
    const fitting::FitSummary ga = render_and_fit(args, out, scene_path, truth, "ga", "fit-paper-ga", false);
    const fitting::FitSummary def = render_and_fit(args, out, scene_path, truth, "auto", "fit", false);
    // Side by side: what the paper's method gets and what `matfit fit` gets by default.
    std::printf("\n%-10s %9s | %12s %9s | %12s %9s\n", "parameter", "truth", "paper's GA", "error %",
                def.plan.name.c_str(), "error %");
    for (std::size_t i = 0; i < def.space.size(); ++i) {
        const std::string& name = def.space.parameters()[i].name;
        const double t = def.truth[i];
        std::printf("%-10s %9.4g | %12.6g %9.3f | %12.6g %9.3f\n", name.c_str(), t, ga.best[i],
                    fitting::percent_error(ga.best[i], t).value_or(NAN), def.best[i],
                    fitting::percent_error(def.best[i], t).value_or(NAN));
    }
    std::printf("%-10s %9s | %22.4e | %22.4e\n", "error", "", ga.final_error, def.final_error);
    std::printf("%-10s %9s | %22zu | %22zu\n", "evals", "", ga.evaluations, def.evaluations);
    std::printf("%-10s %9s | %21.2fs | %21.2fs\n", "time", "", ga.seconds, def.seconds);
    const std::string fit_dir = (out / "fit").string();
    std::printf("images: %s (target), %s/best.png (default fit), %s/gen_*.png (the GA every 10 generations)\n",
                (out / "target.png").string().c_str(), fit_dir.c_str(), (out / "fit-paper-ga").string().c_str());
    std::printf("report: %s (open it in a browser)\n", fitting::write_fit_report(fit_dir).c_str());
    return 0;
}

}  // namespace matfit::app
