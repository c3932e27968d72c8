// matfit compare: how well a material predicts a photograph (the fit's error, without fitting):
// for relighting checks, a fitted material against photographs it was not fitted to.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/core/image.h"
#include "matfit/core/parallel.h"
#include "matfit/fit/objective.h"
#include "matfit/fitting/capture.h"
#include "matfit/optim/scalar.h"
#include "matfit/render/material_io.h"
#include "matfit/scene/scene_io.h"

namespace matfit::app {

namespace {

struct ViewResult {
    double error = 0, signal = 0;
};

// How much of a view's error is the render's overall brightness: the gain g of the render that
// minimises the fit's error (the scale-invariant error of Grosse et al. 2009, "Ground truth dataset
// and baseline evaluations for intrinsic image algorithms", here in the fit's own Y'CbCr metric:
// a 1-D search over ln g), and the per-channel ratio of the target's linear sum to the render's.
// A photograph whose light or exposure is calibrated a few percent off shows it as a gain away
// from 1 whatever the material (docs/real-data.md).
struct Brightness {
    Rgb ratio;         // sum target / sum render per channel (NaN where the render's sum is 0)
    double gain = 1;   // the best gain of the render
    double error = 0;  // the error at that gain
};

// `sum_target`, `sum_render`: the linear sums over the compared pixels.
Brightness brightness(const ShadingCache& cache, const ParameterSpace& space, const Target& target,
                      const Rgb& sum_target, const Rgb& sum_render) {
    Brightness b;
    for (int c = 0; c < 3; ++c)
        b.ratio[c] = sum_render[c] > 0 ? sum_target[c] / sum_render[c] : std::numeric_limits<double>::quiet_NaN();
    ParameterSpace gain_space = space;
    gain_space.add_exposure();  // the one free parameter, searched as its logarithm
    const ImageObjective objective(cache, gain_space, target);
    const double x[1] = {0};
    const optim::ScalarResult r = optim::minimize_scalar(
        [&](double ln_gain) {
            const double v[1] = {ln_gain};
            return objective(v);
        },
        std::log(0.05), std::log(20.0), false, 41, 200, 1e-7);
    b.gain = std::exp(r.x);
    b.error = r.value;
    // A gain of 1 where it is as good (a black render: every gain alike).
    if (const double at_one = objective(x); at_one <= b.error) b.gain = 1, b.error = at_one;
    return b;
}

// One view: prints its error line; with `outdir` writes render.png, target.png, diff.png and
// compare.json there.
ViewResult compare_view(const CompareArgs& args, const Material& material, const fitting::CaptureView& view,
                        bool keep_clipped, const std::string& outdir, const std::string& label) {
    Scene scene = load_scene(view.scene);
    apply_ambient(scene, args.ambient);
    warn_normal_maps(scene);
    const std::string encoding = view.target_encoding.empty() ? args.target_encoding : view.target_encoding;
    const Target target = load_target(view.target, scene.camera, encoding);
    std::visit([&](const auto& m) { ModelTraits<std::decay_t<decltype(m)>>::warn_about(scene); }, material);
    // The space of this one material: every parameter fixed at its value (the cache needs no range).
    ParameterSpace space = ParameterSpace::for_material(material);
    space.fix_all(material);
    RenderOptions options = args.options;
    space.configure(options);
    const RayScene rays(scene);
    const std::vector<std::uint32_t> visible = visible_pixels(scene, rays);
    const std::vector<std::uint8_t> mask =
        view.mask.empty() ? std::vector<std::uint8_t>()
                          : read_mask(view.mask, scene.camera.width, scene.camera.height);
    const std::vector<std::uint32_t> pixels =
        objective_pixels(visible, mask, keep_clipped ? std::span<const std::uint8_t>{} : target.clipped);
    if (pixels.empty())
        throw InputError(label + view.scene + ": the object covers no pixel of the camera (outside clipped pixels" +
                         (mask.empty() ? ")" : ", inside the mask " + view.mask + ")"));
    const auto outside_mask = [&](std::uint32_t p) { return !mask.empty() && !mask[p]; };
    const auto masked = static_cast<std::size_t>(std::count_if(visible.begin(), visible.end(), outside_mask));
    const std::size_t clipped = visible.size() - pixels.size() - masked;
    const ShadingCache cache(scene, rays, pixels, material, options);
    const ImageObjective objective(cache, space, target);
    const ViewResult result{objective.error(material), objective.signal()};
    // The relative RMS difference of the linear radiance over the object (another renderer's image
    // against matfit's: docs/export.md): sqrt(sum |render - target|^2 / sum |target|^2), RGB.
    std::vector<Rgb> shaded(pixels.size());
    cache.shade(material, shaded);
    double diff2 = 0, target2 = 0;
    Rgb sum_target, sum_render;  // for the brightness line
    for (std::size_t i = 0; i < pixels.size(); ++i) {
        const Rgb t = target.linear(pixels[i]), d = shaded[i] - t;
        diff2 += d.r * d.r + d.g * d.g + d.b * d.b;
        target2 += t.r * t.r + t.g * t.g + t.b * t.b;
        sum_target += t;
        sum_render += shaded[i];
    }
    const double relative_rms = target2 > 0 ? std::sqrt(diff2 / target2) : 0;
    const std::string outside = mask.empty() ? "" : ", " + std::to_string(masked) + " outside the mask";
    std::printf("%serror %.6e over %zu object pixels (%zu clipped left out%s), relative RMS %.3f%%  %s vs %s\n",
                label.c_str(), result.error, pixels.size(), clipped, outside.c_str(), 100 * relative_rms,
                args.material.c_str(), view.target.c_str());
    const Brightness bright = brightness(cache, space, target, sum_target, sum_render);
    std::printf(
        "%sbrightness: target / render %.4f %.4f %.4f (R G B, linear sums); at the render's best gain, "
        "%.4f, error %.6e\n",
        label.c_str(), bright.ratio.r, bright.ratio.g, bright.ratio.b, bright.gain, bright.error);

    if (outdir.empty()) return result;
    const std::filesystem::path out(outdir);
    std::filesystem::create_directories(out);
    // The render (the reference renderer), the target as linear radiance, and their difference in
    // display values times 4 (clipped pixels left out of the error in magenta, those outside the
    // mask black).
    const Image img = render(scene, rays, material, options);
    const Image tgt = target.linear_image();
    Image diff(img.width, img.height);
    std::vector<std::uint8_t> used(img.size(), 0);
    for (std::uint32_t p : pixels) used[p] = 1;
    for (std::uint32_t p : visible) {
        if (!used[p]) {
            if (!outside_mask(p)) diff.set(p, Rgb(1, 0, 1));
            continue;
        }
        const EncodedRgb a = encode_for_comparison(img.at(p), target.ldr),
                         b = encode_for_comparison(tgt.at(p), target.ldr);
        diff.set(p,
                 srgb_decode(EncodedRgb{std::min(1.0, 4 * std::abs(a.r - b.r)), std::min(1.0, 4 * std::abs(a.g - b.g)),
                                        std::min(1.0, 4 * std::abs(a.b - b.b))}));
    }
    write_image((out / "render.png").string(), img);
    write_image((out / "target.png").string(), tgt);
    write_image((out / "diff.png").string(), diff);
    Json res;
    res["error"] = result.error;
    res["relative_rms"] = relative_rms;
    res["brightness_ratio"] = Json::array();  // null for a channel the render leaves black
    for (int c = 0; c < 3; ++c)
        res["brightness_ratio"].push_back(std::isnan(bright.ratio[c]) ? Json(nullptr) : Json(bright.ratio[c]));
    res["best_gain"] = bright.gain;
    res["error_at_best_gain"] = bright.error;
    res["pixels"] = pixels.size();
    res["clipped_pixels"] = clipped;
    if (!mask.empty()) res["masked_pixels"] = masked, res["mask"] = view.mask;
    res["scene"] = view.scene;
    res["material"] = args.material;
    res["target"] = view.target;
    res["target_encoding"] = target.raw || !target.ldr ? "linear" : "srgb";
    write_text_atomic((out / "compare.json").string(), res.dump(2) + "\n");
    std::printf("%swrote %s/{render.png,target.png,diff.png,compare.json}\n", label.c_str(), outdir.c_str());
    return result;
}

}  // namespace

int run_compare(const CompareArgs& args) {
    ThreadLimit limit(args.threads);
    check_render_options(args.options);
    const Material material = load_material(args.material);
    const std::vector<fitting::CaptureView> views =
        collect_views("compare", args.scene, args.target, args.views, args.capture, args.mask);
    if (views.size() == 1) {
        compare_view(args, material, views[0], views[0].keep_clipped.value_or(args.keep_clipped), args.outdir, "");
        return 0;
    }
    // Several: each view's error, then the combined one with the fit's weights (fit/objective.h,
    // MultiViewObjective): w_v = mean_u(s_u) / (V s_v).
    std::vector<ViewResult> results;
    for (std::size_t v = 0; v < views.size(); ++v) {
        const std::string label = "view " + std::to_string(v + 1) + ": ";
        const std::string dir =
            args.outdir.empty() ? "" : (std::filesystem::path(args.outdir) / ("view_" + std::to_string(v + 1))).string();
        results.push_back(compare_view(args, material, views[v], views[v].keep_clipped.value_or(args.keep_clipped), dir,
                                       label));
    }
    std::vector<double> signals;
    for (const auto& r : results) signals.push_back(r.signal);
    const std::vector<double> weights = view_weights(signals);
    double combined = 0;
    for (std::size_t v = 0; v < results.size(); ++v) combined += weights[v] * results[v].error;
    std::printf("combined error %.6e over %zu views (each weighted by its signal, as a fit's)\n", combined,
                results.size());
    return 0;
}

}  // namespace matfit::app
