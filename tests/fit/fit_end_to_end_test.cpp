#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "matfit/core/error.h"
#include "matfit/core/parallel.h"
#include "matfit/fit/objective.h"
#include "matfit/fit/phong_linear.h"
#include "matfit/fit/plastic_linear.h"
#include "matfit/optim/ga.h"
#include "matfit/render/renderer.h"
#include "test_util.h"

namespace matfit {

// A Phong sphere under three point lights, rendered, then fitted back with a fixed seed.
static Scene three_light_sphere() {
    Scene s;
    s.camera.eye = {0, 0, 4};
    s.camera.look_at = {0, 0, 0};
    s.camera.fov_y_deg = 35;
    s.camera.width = s.camera.height = 96;
    s.shapes.push_back(Sphere{{0, 0, 0}, 1});
    s.lights.push_back(PointLight{{3, 3, 4}, Rgb(14, 14, 14)});
    s.lights.push_back(PointLight{{-4, 1, 2}, Rgb(6, 6, 6)});
    s.lights.push_back(PointLight{{0, -3, 3}, Rgb(3, 3, 3)});
    return s;
}

TEST(Objective, ZeroAtTheTruthAndPositiveElsewhere) {
    const Scene s = three_light_sphere();
    const RayScene rays(s);
    const PhongMaterial truth{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12};
    Target t{"t.exr", render(s, rays, truth), false};
    const auto px = visible_pixels(s, rays);
    const ShadingCache cache(s, rays, px, truth);
    const ParameterSpace space = ParameterSpace::phong();
    const ImageObjective f(cache, space, t);
    EXPECT_LT(f.error(truth), 1e-12);
    PhongMaterial off = truth;
    off.ks = 0.5;
    EXPECT_GT(f.error(off), 1e-6);
}

// Batches of the first 1, 2 and all of xs give bit for bit the errors of one-at-a-time evaluation,
// at 1 and 2 threads; the candidates after the first are not the target (error > 1e-6).
static void expect_batches_equal_one_at_a_time(const ImageObjective& f, const std::vector<std::vector<double>>& xs) {
    std::vector<double> one;
    for (const auto& x : xs) one.push_back(f(x));
    EXPECT_GT(*std::min_element(one.begin() + 1, one.end()), 1e-6);
    for (int threads : {1, 2}) {
        const ThreadLimit limit(threads);
        for (std::size_t size : {std::size_t{1}, std::size_t{2}, xs.size()}) {
            std::vector<double> out(size);
            f.evaluate(std::span(xs).first(size), out);
            for (std::size_t i = 0; i < size; ++i) EXPECT_EQ(out[i], one[i]) << threads << " threads, batch " << size << ", candidate " << i;
        }
    }
}

// A batch gives bit for bit the errors of one-at-a-time evaluation, whether its candidates run
// one per worker (batch >= workers) or in turn with their pixels spread, at 1 and 2 threads.
TEST(Objective, BatchEvaluationEqualsOneAtATime) {
    const Scene s = three_light_sphere();
    const RayScene rays(s);
    const PhongMaterial truth{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12};
    Target t{"t.exr", render(s, rays, truth), false};
    const ShadingCache cache(s, rays, visible_pixels(s, rays), truth);
    const ParameterSpace space = ParameterSpace::phong();
    const ImageObjective f(cache, space, t);
    std::vector<std::vector<double>> xs;
    for (int i = 0; i < 5; ++i) xs.push_back({0.1 * i, 0.2, 0.3, 0.05 * i, 3.0 + i});
    expect_batches_equal_one_at_a_time(f, xs);
}

// The same for the translucent model, whose batches shade each block for all candidates at once
// (ShadingCache::shade_blocks_many): bit for bit the errors of one-at-a-time evaluation, at 1 and
// 2 threads, with every component on and a target of another material.
// The translucent model with 20 candidates: batches of 8 or more put candidates in lanes (one
// record at a time), smaller ones go candidate by candidate, and the batch of 20 does both (16 in
// lanes, the last 4 on their own, as the profile intervals' rounds of 17-18), so both ways must
// give a candidate the same bits; with white lights (one chromaticity: the tables scalar),
// coloured ones (per channel), and white lights with fitted ambient light.
TEST(Objective, TranslucentBatchEvaluationEqualsOneAtATime) {
    for (const int variant : {0, 1, 2}) {
        const bool coloured = variant == 1, with_ambient = variant == 2;
        Scene s;
        s.camera.eye = {0, 0, 80};
        s.camera.fov_y_deg = 35;
        s.camera.width = s.camera.height = 32;
        s.shapes.push_back(Sphere{{0, 0, 0}, 20});
        s.lights.push_back(PointLight{{60, 40, 60}, Rgb(6000, 6000, 6000)});
        s.lights.push_back(PointLight{{-50, 10, 40}, coloured ? Rgb(2000, 1000, 500) : Rgb(2000, 2000, 2000)});
        const RayScene rays(s);
        RenderOptions opt;
        opt.dipole.spacing_mm = 2.0;
        opt.ambient_terms = with_ambient;
        opt.ambient_rays = 8;
        const ShadingCache cache(s, rays, visible_pixels(s, rays), DipoleMaterial{}, opt);
        DipoleMaterial truth;
        truth.eta = 1.4;
        truth.sigma_s = Rgb(2, 1.5, 1);
        truth.sigma_a = Rgb(0.01, 0.02, 0.05);
        const Target t{"t.exr", cache.image(truth), false};
        ParameterSpace space = ParameterSpace::dipole();
        if (with_ambient) space.add_ambient(1e-3, 1e-4);
        const ImageObjective f(cache, space, t);
        std::vector<std::vector<double>> xs;
        for (int i = 0; i < 20; ++i) {
            DipoleMaterial m = truth;
            m.eta = 1.1 + 0.04 * i;
            m.g = -0.6 + 0.06 * i;
            m.sigma_a = truth.sigma_a * (1.0 + 0.5 * i);
            m.sigma_s = truth.sigma_s * (i % 3 == 2 ? 40.0 : 1.0);  // some deep enough to leave nodes out
            std::vector<double> x = space.from_material(m);
            if (with_ambient)  // the free vector ends with the ambient radiance (ambient_r, g, b)
                for (int c = 0; c < 3; ++c) x[x.size() - 3 + c] = 1e-4 * (1 + i % 4) * (1 + c);
            xs.push_back(x);
        }
        SCOPED_TRACE(coloured ? "coloured lights" : with_ambient ? "white lights, ambient" : "white lights");
        expect_batches_equal_one_at_a_time(f, xs);
    }
}

// The same for the plastic model, each candidate with its own (alpha, eta), so that a batch's
// coating tables are computed in parallel (ShadingCache::shade_blocks_many prepares a
// generation's candidates on every worker): bit for bit the one-at-a-time errors at 1 and 2 threads.
TEST(Objective, PlasticBatchEvaluationEqualsOneAtATime) {
    const Scene s = three_light_sphere();
    const RayScene rays(s);
    const PlasticMaterial truth{.kd = {0.5, 0.3, 0.2}, .alpha = 0.15, .eta = 1.5, .ks = 1};
    const ShadingCache cache(s, rays, visible_pixels(s, rays), truth);
    const Target t{"t.exr", cache.image(truth), false};
    const ParameterSpace space = ParameterSpace::for_material(PlasticMaterial{});
    const ImageObjective f(cache, space, t);
    std::vector<std::vector<double>> xs;
    for (int i = 0; i < 6; ++i) {
        PlasticMaterial m = truth;
        m.alpha = 0.05 + 0.07 * i;
        m.eta = 1.2 + 0.23 * i;
        m.kd = truth.kd * (0.8 + 0.1 * i);
        xs.push_back(space.from_material(m));
    }
    expect_batches_equal_one_at_a_time(f, xs);
}

// The linear solve recovers kd and ks exactly from a linear render at the true b (an independent
// check: the truth is known), and from its 8-bit encoding to within the quantisation.
TEST(PhongLinear, RecoversKdAndKsGivenTheHighlightAngle) {
    const Scene s = three_light_sphere();
    const RayScene rays(s);
    const PhongMaterial truth{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12};
    const ShadingCache cache(s, rays, visible_pixels(s, rays), truth);
    const Target hdr{"t.exr", cache.image(truth), false};
    const PhongLinearSolution a = solve_phong_linear(cache, hdr, 12);
    // The fit path shades in single precision: the target carries the material rounded to float
    // (relative 6e-8), which the solve gives back.
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a.kd[c], truth.kd[c], 1e-7);
    EXPECT_NEAR(a.ks, truth.ks, 1e-7);
    Image ldr = hdr.image;
    for (std::uint32_t p : cache.pixels()) {
        const EncodedRgb e = srgb_encode(clamp01(ldr.at(p)));
        ldr.set(p, Rgb(std::round(e.r * 255) / 255, std::round(e.g * 255) / 255, std::round(e.b * 255) / 255));
    }
    const PhongLinearSolution b = solve_phong_linear(cache, Target{"t.png", ldr, true}, 12);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(b.kd[c], truth.kd[c], 5e-3);
    EXPECT_NEAR(b.ks, truth.ks, 5e-3);
}

// Plastic's linear solve at the true coating: kd (linear and nonlinear), ks and an ambient light
// back from the fit path's render; ks held fixed when asked.
TEST(PlasticLinear, RecoversKdKsAndTheAmbientGivenTheCoating) {
    Scene s = three_light_sphere();
    s.shapes.push_back(Sphere{{1.0, 0.8, 0.8}, 0.3});
    const RayScene rays(s);
    RenderOptions options;
    options.ambient_terms = true;
    for (bool nonlinear : {false, true}) {
        const PlasticMaterial truth{.kd = {0.6, 0.3, 0.2}, .alpha = 0.15, .eta = 1.45, .ks = 0.7, .nonlinear = nonlinear};
        const Rgb ambient(0.1, 0.05, 0.02);
        const ShadingCache cache(s, rays, visible_pixels(s, rays), truth, options);
        const Target hdr{"t.exr", cache.image(truth, &ambient), false};
        PlasticLinearProblem problem;
        problem.solve_ambient = true;
        const PlasticLinearSolution a = solve_plastic_linear(cache, hdr, truth, problem);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(a.material.kd[c], truth.kd[c], 1e-4) << nonlinear;
        EXPECT_NEAR(a.material.ks, truth.ks, 1e-4) << nonlinear;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(a.ambient[c], ambient[c], 1e-4) << nonlinear;
        // ks fixed at a wrong value: kd absorbs what it can, ks stays.
        problem = PlasticLinearProblem{.solve_ks = false, .solve_ambient = false, .ambient = ambient};
        PlasticMaterial at = truth;
        at.ks = 0.3;
        EXPECT_EQ(solve_plastic_linear(cache, hdr, at, problem).material.ks, 0.3);
        at.ks = truth.ks;
        const PlasticLinearSolution b = solve_plastic_linear(cache, hdr, at, problem);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(b.material.kd[c], truth.kd[c], 1e-9) << nonlinear;
    }
}

// A 16-bit PNG holding linear values (raw camera data, as DiLiGenT's): read as linear with
// --target-encoding linear, it matches its render (to 16-bit quantisation); read as sRGB it does
// not. Pixels at >= 99% of full scale are marked clipped and left out of the objective's pixels.
TEST(Target, LinearIntegerImagesAndClippedPixels) {
    Scene s = three_light_sphere();
    s.exposure = 3;  // so that the highlights clip
    const RayScene rays(s);
    const PhongMaterial truth{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12};
    const auto px = visible_pixels(s, rays);
    const ShadingCache cache(s, rays, px, truth);
    const Image linear = cache.image(truth);
    // write_image encodes to sRGB: hand it the decoded image so that the file stores the linear values.
    Image pre(linear.width, linear.height);
    std::size_t saturated = 0;
    for (std::size_t p = 0; p < linear.size(); ++p) {
        const Rgb v = clamp01(linear.at(p));
        pre.set(p, srgb_decode(EncodedRgb{v.r, v.g, v.b}));
        saturated += std::max({v.r, v.g, v.b}) >= Target::kClipLevel;
    }
    const auto dir = testing::temp_dir();
    const std::string file = (dir / "raw.png").string();
    write_image(file, pre, 16);
    const Target raw = load_target(file, s.camera, "linear");
    EXPECT_TRUE(raw.ldr);
    EXPECT_FALSE(raw.encoded());
    const ParameterSpace space = ParameterSpace::phong();
    EXPECT_LT(ImageObjective(cache, space, raw).error(truth), 1e-8);
    EXPECT_GT(ImageObjective(cache, space, load_target(file, s.camera)).error(truth), 1e-3);  // read as sRGB
    ASSERT_GT(saturated, 0u);
    std::size_t flagged = 0;
    for (auto c : raw.clipped) flagged += c;
    EXPECT_EQ(flagged, saturated);
    EXPECT_EQ(objective_pixels(px, {}, raw.clipped).size() + saturated, px.size());
    EXPECT_THROW(load_target(file, s.camera, "gamma"), InputError);
}

TEST(Objective, LdrTargetsClampCandidatesLikeACamera) {
    Scene s = three_light_sphere();
    s.exposure = 4;  // saturates much of the sphere
    const RayScene rays(s);
    const PhongMaterial truth{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12};
    Image img = render(s, rays, truth);
    for (std::size_t i = 0; i < img.size(); ++i) {  // what a PNG would store: encoded, clamped
        const EncodedRgb e = encode_for_comparison(img.at(i), true);
        img.set(i, Rgb(e.r, e.g, e.b));
    }
    const auto px = visible_pixels(s, rays);
    const ShadingCache cache(s, rays, px, truth);
    const ParameterSpace space = ParameterSpace::phong();
    EXPECT_LT(ImageObjective(cache, space, Target{"t.png", img, true}).error(truth), 1e-12);
    EXPECT_GT(ImageObjective(cache, space, Target{"t.exr", img, false}).error(truth), 1e-4);
}

// The error's vectorised block comparison against the per-pixel formula (the residuals: sRGB
// through srgb_encode_fast, Y'CbCr, squared norm, one pixel at a time), on an LDR target (values
// clamped) and an HDR one whose highlights exceed 1 (the exact curve above 1), each at a material
// other than the target's. Only the order of the additions differs.
TEST(Objective, BlockComparisonMatchesThePerPixelFormula) {
    Scene s = three_light_sphere();
    s.exposure = 3;  // highlights above 1
    const RayScene rays(s);
    const PhongMaterial truth{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12};
    const auto px = visible_pixels(s, rays);
    const ShadingCache cache(s, rays, px, truth);
    const ParameterSpace space = ParameterSpace::phong();
    const PhongMaterial other{.kd = {0.3, 0.5, 0.4}, .ks = 0.7, .highlight_angle_deg = 20};
    const std::vector<double> x = space.from_material(other);
    Image hdr = render(s, rays, truth), ldr = hdr;
    double max_value = 0;
    for (std::size_t i = 0; i < hdr.size(); ++i) {
        const EncodedRgb e = encode_for_comparison(hdr.at(i), true);
        ldr.set(i, Rgb(e.r, e.g, e.b));
        max_value = std::max({max_value, hdr.at(i).r, hdr.at(i).g, hdr.at(i).b});
    }
    ASSERT_GT(max_value, 1.5);
    for (const Target& t : {Target{"t.png", ldr, true}, Target{"t.exr", hdr, false}}) {
        const ImageObjective f(cache, space, t);
        const std::vector<double> r = f.residuals(x);
        double sum = 0;
        for (double v : r) sum += v * v;
        const double want = sum / static_cast<double>(px.size());
        EXPECT_GT(want, 1e-4) << t.file;
        EXPECT_NEAR(f(x), want, 1e-12 * want) << t.file;
    }
}

TEST(FitEndToEnd, PhongSphereEveryParameterWithinFivePercent) {
    const Scene s = three_light_sphere();
    const RayScene rays(s);
    const PhongMaterial truth{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12};
    const Target t{"t.exr", render(s, rays, truth), false};
    const auto px = visible_pixels(s, rays);
    const ShadingCache cache(s, rays, px, truth);
    const ParameterSpace space = ParameterSpace::phong();
    const ImageObjective f(cache, space, t);
    optim::GaOptions o;  // the paper's settings, but a lower mutation probability and 100 generations
    o.mutation = 0.3;
    o.generations = 100;
    o.seed = 1;
    const optim::GaResult r = run_ga(f, space.free_bounds(), space.free_paper_initial(), o);
    const std::vector<double> want = space.from_material(truth);
    for (std::size_t i = 0; i < want.size(); ++i)
        EXPECT_NEAR(r.best[i], want[i], 0.05 * want[i]) << space.parameters()[i].name;
}

}  // namespace matfit
