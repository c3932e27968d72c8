#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "matfit/core/rng.h"
#include "matfit/fit/uncertainty.h"
#include "matfit/optim/local.h"
#include "matfit/render/renderer.h"

namespace matfit {

static Scene sphere_scene(int size) {
    Scene s;
    s.camera.eye = {0, 0, 4};
    s.camera.fov_y_deg = 35;
    s.camera.width = s.camera.height = size;
    s.shapes.push_back(Sphere{{0, 0, 0}, 1});
    s.lights.push_back(PointLight{{3, 3, 4}, Rgb(14, 14, 14)});
    s.lights.push_back(PointLight{{-4, 1, 2}, Rgb(6, 6, 6)});
    return s;
}

// An LDR target: the fit path's render of `m`, display-encoded, plus Gaussian noise of `sigma` per
// channel (none when sigma is 0).
static Target noisy_target(const Scene& s, const ShadingCache& cache, const Material& m, double sigma, Rng& rng) {
    Image img = cache.image(m);
    for (std::uint32_t p : cache.pixels()) {
        const EncodedRgb e = srgb_encode(clamp01(img.at(p)));
        Rgb v{e.r, e.g, e.b};
        for (int c = 0; c < 3; ++c) {
            // Box-Muller.
            const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
            v[c] += sigma * std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
        }
        img.set(p, v);
    }
    (void)s;
    return Target{"t.png", img, true};
}

// The independent check: refit many noisy copies of one image and compare the spread of the
// fitted parameters with the predicted standard deviations.
TEST(Uncertainty, PredictedSpreadMatchesRepeatedFitsToNoisyImages) {
    const Scene s = sphere_scene(40);
    const RayScene rays(s);
    const PhongMaterial truth{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12};
    const ShadingCache cache(s, rays, visible_pixels(s, rays), truth);
    const ParameterSpace space = ParameterSpace::phong();
    const std::vector<double> x_true = space.from_material(truth);  // all free, no log parameters
    const double sigma = 0.02;
    Rng rng(3, 0, 0, 0);
    const Target clean = noisy_target(s, cache, truth, 0.0, rng);
    const ImageObjective f_clean(cache, space, clean);
    const UncertaintyReport predicted = estimate_uncertainty(f_clean, space, x_true, sigma);
    ASSERT_EQ(predicted.parameters.size(), x_true.size());
    EXPECT_EQ(predicted.pixel_sigma, sigma);  // noise-free: the floor sets it
    EXPECT_LT(predicted.residual_sigma, 1e-3);

    const int fits = 30;
    std::vector<double> sum(x_true.size()), sum2(x_true.size());
    for (int k = 0; k < fits; ++k) {
        const Target t = noisy_target(s, cache, truth, sigma, rng);
        const ImageObjective f(cache, space, t);
        optim::LocalOptions lo;
        lo.max_evaluations = 600;
        lo.x_tolerance = 1e-7;
        const auto r = optim::refine_local(f, space.free_bounds(), x_true, lo);
        if (k == 0) {  // the residuals of a noisy image give back its noise
            const UncertaintyReport from_residuals = estimate_uncertainty(f, space, r.best, 0.0);
            EXPECT_NEAR(from_residuals.residual_sigma / sigma, 1.0, 0.05);
        }
        for (std::size_t j = 0; j < x_true.size(); ++j) {
            sum[j] += r.best[j] - x_true[j];
            sum2[j] += (r.best[j] - x_true[j]) * (r.best[j] - x_true[j]);
        }
    }
    for (std::size_t j = 0; j < x_true.size(); ++j) {
        const double mean = sum[j] / fits, sd = std::sqrt(sum2[j] / fits - mean * mean);
        const double want = *predicted.parameters[j].sigma;
        std::printf("%s: repeated fits %.3g, predicted %.3g\n", predicted.parameters[j].name.c_str(), sd, want);
        EXPECT_GT(sd / want, 0.65) << predicted.parameters[j].name << ": repeated fits " << sd << ", predicted "
                                   << want;
        EXPECT_LT(sd / want, 1.5) << predicted.parameters[j].name << ": repeated fits " << sd << ", predicted " << want;
        EXPECT_TRUE(predicted.parameters[j].constrained) << predicted.parameters[j].name;
    }
}

// A case built to be unidentifiable: multiple scattering alone sees sigma_s and g only through
// sigma_s' = (1 - g) sigma_s, so g and the three sigma_s cannot be told apart; eta and sigma_a can.
TEST(Uncertainty, FlagsParametersTheImageDoesNotDetermine) {
    Scene s = sphere_scene(32);
    s.unit_mm = 10;  // a 20 mm sphere
    const RayScene rays(s);
    DipoleMaterial truth;
    truth.eta = 1.4;
    truth.g = 0.3;
    truth.sigma_s = {1.0, 1.5, 2.0};
    truth.sigma_a = {0.05, 0.08, 0.1};
    truth.single = truth.specular = false;
    const ParameterSpace space = ParameterSpace::dipole(truth);
    RenderOptions opt;
    opt.dipole_cache.eta_min = 1.0;
    opt.dipole_cache.eta_max = 2.0;
    const ShadingCache cache(s, rays, visible_pixels(s, rays), truth, opt);
    Rng rng(1, 0, 0, 0);
    const Target t = noisy_target(s, cache, truth, 0.0, rng);
    const ImageObjective f(cache, space, t);
    std::vector<double> x;
    const auto full = space.from_material(truth);
    for (std::size_t i : space.free_indices()) x.push_back(space.parameters()[i].log ? std::log(full[i]) : full[i]);
    const UncertaintyReport rep = estimate_uncertainty(f, space, x, kEightBitNoise);
    for (const auto& p : rep.parameters) {
        const bool confounded = p.name == "g" || p.name.rfind("sigma_s", 0) == 0;
        EXPECT_EQ(p.constrained, !confounded) << p.name << " sigma " << p.sigma.value_or(-1);
        if (confounded) {
            EXPECT_FALSE(p.correlated_with.empty()) << p.name;
        }
    }
}

}  // namespace matfit
