#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

#include "matfit/core/parallel.h"
#include "matfit/core/rng.h"
#include "matfit/render/bssrdf.h"
#include "matfit/render/dipole_cache.h"
#include "matfit/render/dipole_kernels.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"

namespace matfit {

// The low-rank Fresnel basis against the exact transmittance at cosines and eta values off its
// grids: the bound its comment states over [1, 2], a tighter fit over a narrow range, and the
// constant of the diffuse-entry convention.
TEST(FresnelBasis, ReproducesTheTransmittanceOverTheRange) {
    auto worst = [](const FresnelBasis& basis, double lo, double hi, bool diffuse) {
        double w = 0;
        for (int i = 0; i <= 40; ++i) {
            const double eta = lo + (hi - lo) * (i + 0.37) / 41.0;
            const auto a = basis.coefficients(eta, diffuse);
            for (int k = 0; k <= 1000; ++k) {
                const double c = (k + 0.5) / 1001.0;
                double v[FresnelBasis::kSize] = {};
                basis.add(c, 1.0, v);
                double approx = 0;
                for (int m = 0; m < FresnelBasis::kSize; ++m) approx += a[m] * v[m];
                w = std::max(w, c * std::abs(approx - (diffuse ? 1.0 : fresnel_ft(eta, c))));
            }
        }
        return w;
    };
    const FresnelBasis wide(1.0, 2.0), narrow(1.4, 1.6);
    EXPECT_LT(worst(wide, 1.0, 2.0, false), 5e-3);  // the worst just above eta = 1 (Ft's cut-off at grazing)
    EXPECT_LT(worst(wide, 1.05, 2.0, false), 5e-4);
    EXPECT_LT(worst(narrow, 1.4, 1.6, false), 1e-5);
    EXPECT_LT(worst(wide, 1.0, 2.0, true), 5e-3);
}

// A random material inside the fit's search box, coefficients log-uniform.
static DipoleMaterial random_material(Rng& rng) {
    auto log_uniform = [&](double lo, double hi) { return std::exp(rng.uniform(std::log(lo), std::log(hi))); };
    DipoleMaterial m;
    m.eta = rng.uniform(1.0, 2.0);
    m.g = rng.uniform(-0.9, 0.9);
    for (int c = 0; c < 3; ++c) {
        m.sigma_s[c] = log_uniform(0.01, 100);
        m.sigma_a[c] = log_uniform(1e-4, 10);
    }
    m.highlight_angle_deg = rng.uniform(0.5, 60);
    return m;
}

static double rms_relative(const Image& a, const Image& b, std::span<const std::uint32_t> pixels) {
    double num = 0, den = 0;
    for (std::uint32_t p : pixels) {
        const Rgb x = a.at(p), y = b.at(p);
        for (int c = 0; c < 3; ++c) {
            num += (x[c] - y[c]) * (x[c] - y[c]);
            den += y[c] * y[c];
        }
    }
    return std::sqrt(num / den);
}

struct CacheCase {
    const char* name;
    Scene scene;
};

static Scene small_bunny() {
    Scene s = load_scene(std::string(MATFIT_SOURCE_DIR) + "/scenes/bunny/scene.json");
    s.camera.width = s.camera.height = 48;
    return s;
}

static Scene sphere_scene() {
    Scene s;
    s.camera.eye = {0, 0, 80};
    s.camera.fov_y_deg = 35;
    s.camera.width = s.camera.height = 40;
    s.shapes.push_back(Sphere{{0, 0, 0}, 20});
    s.lights.push_back(PointLight{{60, 40, 60}, Rgb(6000, 5000, 4000)});
    s.lights.push_back(DirectionalLight{{-1, 0, -0.3}, Rgb(0.2, 0.2, 0.3)});
    return s;
}

// The cache and the reference renderer on the same irradiance points (1 mm), the reference's single
// scattering with 128 stratified samples per channel.
static RenderOptions cache_test_options() {
    RenderOptions opt;
    opt.dipole.spacing_mm = 1.0;
    opt.dipole.single.samples = 128;
    return opt;
}

// The fit's tabulated path against the reference renderer at random materials over the whole search
// box, each component separately and together, same points (spacing) for both.
// The half-precision storage of two single-scattering fields (dipole_kernels.h), against an
// independent decoding of binary16 (sign, 5-bit exponent, 10-bit mantissa, subnormals below 2^-14)
// in double: the read-back equals it, the stored half is the nearest one (no neighbour closer, ties
// to the even mantissa), zero stays zero, and the error stays within half a unit in the last
// place: relative 2^-11 from 2^-14 up, absolute 2^-25 below, over a dense sweep of the fields'
// ranges (ds in mm from 1e-3, 1 - cosine in [0, 2]).
TEST(DipoleCache, HalfPrecisionFieldsStayWithinTheirBound) {
    using dipole_kernels::from_half;
    using dipole_kernels::to_half;
    auto decode = [](std::uint16_t h) {
        const int e = (h >> 10) & 0x1f, m = h & 0x3ff;
        const double v = e == 0 ? std::ldexp(m, -24) : std::ldexp(1024 + m, e - 25);
        return (h & 0x8000) ? -v : v;
    };
    EXPECT_EQ(from_half(to_half(0.0f)), 0.0f);
    EXPECT_EQ(to_half(2.0f), 0x4000);
    EXPECT_EQ(to_half(65504.0f), 0x7bff);         // the largest half
    EXPECT_EQ(to_half(65520.0f), 0x7c00);         // rounds to infinity
    EXPECT_EQ(to_half(0x1p-24f), 0x0001);         // the smallest subnormal
    EXPECT_EQ(to_half(0x1p-25f), 0x0000);         // a tie: to even (0)
    EXPECT_EQ(to_half(1.0f + 0x1p-11f), 0x3c00);  // a tie: to the even mantissa
    EXPECT_EQ(to_half(1.0f + 3 * 0x1p-11f), 0x3c02);
    double worst_relative = 0, worst_absolute = 0;
    for (double x = 1e-9; x < 32768; x *= 1.0007) {
        const float v = static_cast<float>(x);
        const std::uint16_t h = to_half(v);
        const float back = from_half(h);
        ASSERT_EQ(static_cast<double>(back), decode(h)) << x;
        const double err = std::abs(decode(h) - v);
        ASSERT_LE(err, std::abs(decode(static_cast<std::uint16_t>(h + 1)) - v)) << x;
        if (h > 0) {
            ASSERT_LE(err, std::abs(decode(static_cast<std::uint16_t>(h - 1)) - v)) << x;
        }
        if (v >= 0x1p-14f)
            worst_relative = std::max(worst_relative, err / v);
        else
            worst_absolute = std::max(worst_absolute, err);
    }
    std::printf("half precision: relative error %.3e (bound %.3e), absolute below 2^-14 %.3e (bound %.3e)\n",
                worst_relative, std::ldexp(1.0, -11), worst_absolute, std::ldexp(1.0, -25));
    EXPECT_LE(worst_relative, std::ldexp(1.0, -11));
    EXPECT_GT(worst_relative, std::ldexp(1.0, -12));  // it is rounded: the bound is the one that applies
    EXPECT_LE(worst_absolute, std::ldexp(1.0, -25));
}

// The eta nodes of the single-scattering tables on the search box [1, 2] (dipole_cache.cpp: evenly
// in sqrt(eta - 1)), and the bound single scattering alone is held to between them: 3%, and
// kClearMediumTolerance where a channel's mean free path is over 3 mm (sigma_t < 0.3 per mm), whose
// single scattering gathers light along the whole refracted ray through the bunny: there the image
// itself is no linear function of eta between nodes (docs/models.md, "Fit path accuracy").
static constexpr double kSingleTolerance = 0.03, kClearMediumTolerance = 0.08;
static bool clear_medium(const DipoleMaterial& m) {
    for (int c = 0; c < 3; ++c)
        if (m.sigma_s[c] + m.sigma_a[c] < 0.3) return true;
    return false;
}

TEST(DipoleCache, MatchesTheReferenceRendererAcrossTheBounds) {
    // RMS relative error bounds per component (docs/models.md, "Fit path accuracy").
    const char* names[4] = {"multiple", "single", "specular", "all"};
    // The bound is 0.5% for the model; single scattering alone, a small term, is held to 3%
    // (clear media: kClearMediumTolerance).
    const double tol[4] = {0.005, kSingleTolerance, 1e-5, 0.005};
    for (const auto& [name, scene] : {CacheCase{"sphere", sphere_scene()}, CacheCase{"bunny", small_bunny()}}) {
        const RayScene rays(scene);
        const auto pixels = visible_pixels(scene, rays);
        const RenderOptions opt = cache_test_options();
        const ShadingCache cache(scene, rays, pixels, DipoleMaterial{}, opt);
        Rng rng(7, 0, 0, 0);
        double worst[4] = {}, worst_clear = 0;
        for (int trial = 0; trial < 6; ++trial) {
            DipoleMaterial m = random_material(rng);
            for (int comp = 0; comp < 4; ++comp) {
                m.multiple = comp == 0 || comp == 3;
                m.single = comp == 1 || comp == 3;
                m.specular = comp == 2 || comp == 3;
                const double err = rms_relative(cache.image(m), render(scene, rays, m, opt), pixels);
                const bool clear = comp == 1 && clear_medium(m);
                (clear ? worst_clear : worst[comp]) = std::max(clear ? worst_clear : worst[comp], err);
                EXPECT_LT(err, clear ? kClearMediumTolerance : tol[comp])
                    << name << " trial " << trial << " " << names[comp] << ": eta " << m.eta << " g " << m.g
                    << " sigma_s " << m.sigma_s.r << "," << m.sigma_s.g << "," << m.sigma_s.b << " sigma_a "
                    << m.sigma_a.r << "," << m.sigma_a.g << "," << m.sigma_a.b;
            }
        }
        std::printf("%s: worst RMS relative error of the cache: multiple %.4f, single %.4f (clear media %.4f), "
                    "specular %.2e, all %.4f\n",
                    name, worst[0], worst[1], worst_clear, worst[2], worst[3]);
    }
}

// Single scattering of media from nearly transparent to dense, where the fit path integrates only
// as deep as 20 mean free paths of the least extinguished channel (from all the nodes for sigma_t
// 0.02 per mm to the shallowest few for 110 per mm), against the reference renderer's stratified
// estimate: within the 3% bound of MatchesTheReferenceRendererAcrossTheBounds at an eta node (1.36),
// where no interpolation in eta enters, and between two nodes (1.49) within the bound for each
// medium (kClearMediumTolerance for the clear ones). The mixed case (two dense channels, one
// clear) checks that the clear channel still sees every node it needs.
// Single scattering alone (g 0.3) of the two single-scattering tests below.
static DipoleMaterial single_only(double eta, const Rgb& sigma_s, const Rgb& sigma_a) {
    DipoleMaterial m;
    m.eta = eta;
    m.g = 0.3;
    m.sigma_s = sigma_s;
    m.sigma_a = sigma_a;
    m.multiple = m.specular = false;
    return m;
}

TEST(DipoleCache, SingleScatteringAtEveryDepthOfTheMedium) {
    for (const auto& [name, scene] : {CacheCase{"sphere", sphere_scene()}, CacheCase{"bunny", small_bunny()}}) {
        const RayScene rays(scene);
        const auto pixels = visible_pixels(scene, rays);
        const RenderOptions opt = cache_test_options();
        const ShadingCache cache(scene, rays, pixels, DipoleMaterial{}, opt);
        const Rgb sigma_s[] = {{0.01, 0.01, 0.01}, {1, 1, 1}, {20, 20, 20}, {100, 100, 100}, {100, 60, 0.05}};
        for (const Rgb& ss : sigma_s)
            for (const double eta : {1.36, 1.49}) {  // a node (1 + 0.6^2), and halfway to the next in sqrt(eta - 1)
                const DipoleMaterial m = single_only(eta, ss, {0.01, 0.02, 0.04});
                const double err = rms_relative(cache.image(m), render(scene, rays, m, opt), pixels);
                EXPECT_LT(err, eta != 1.36 && clear_medium(m) ? kClearMediumTolerance : kSingleTolerance)
                    << name << " eta " << eta << " sigma_s " << ss.r << "," << ss.g << "," << ss.b;
                std::printf("%s, eta %.2f, sigma_s %g,%g,%g: single scattering RMS relative error %.4f\n", name, eta,
                            ss.r, ss.g, ss.b, err);
            }
    }
}

// What the depth truncation leaves out (DipoleCacheOptions::single_depth_mfp): the fit path's
// images at the default depth against the same tables integrated to every node, for media from
// nearly transparent to dense and random materials across the bounds, a check that needs no
// reference renderer's noise. Past the depth each node's exponent is below exp(-20); what moves
// more is the path limit's skipping of a light whose lit nodes all lie beyond the depth, which
// also drops what a candidate's linear interpolation between such a node and an unlit one adds:
// next to a node lit from behind its normal the path length falls steeply towards s (a grazing
// entry), light the nodes do not resolve either way. Both within a thirtieth of the bounds
// against the reference renderer (MatchesTheReferenceRendererAcrossTheBounds: 3% single
// scattering, 0.5% the whole model); measured 8e-5 and 9e-7 (bunny).
TEST(DipoleCache, SingleScatteringDepthTruncationIsFarWithinTheCachesBounds) {
    for (const auto& [name, scene] : {CacheCase{"sphere", sphere_scene()}, CacheCase{"bunny", small_bunny()}}) {
        const RayScene rays(scene);
        const auto pixels = visible_pixels(scene, rays);
        RenderOptions opt = cache_test_options();
        const ShadingCache cache(scene, rays, pixels, DipoleMaterial{}, opt);
        opt.dipole_cache.single_depth_mfp = INFINITY;
        const ShadingCache every_node(scene, rays, pixels, DipoleMaterial{}, opt);
        std::vector<DipoleMaterial> ms;
        for (const Rgb& ss : {Rgb{0.01, 0.01, 0.01}, Rgb{1, 1, 1}, Rgb{20, 20, 20}, Rgb{100, 100, 100}, Rgb{100, 60, 0.05}})
            ms.push_back(single_only(1.49, ss, {0.01, 0.02, 0.04}));
        Rng rng(11, 0, 0, 0);
        for (int trial = 0; trial < 6; ++trial) ms.push_back(random_material(rng));
        double worst_single = 0, worst_all = 0;
        for (const DipoleMaterial& m : ms) {
            const double err = rms_relative(cache.image(m), every_node.image(m), pixels);
            (m.multiple ? worst_all : worst_single) = std::max(m.multiple ? worst_all : worst_single, err);
        }
        EXPECT_LT(worst_single, 1e-3) << name;
        EXPECT_LT(worst_all, 1e-5) << name;
        std::printf("%s: the depth truncation's RMS relative change: single scattering alone %.2e, the whole model %.2e\n",
                    name, worst_single, worst_all);
    }
}

// Single scattering across eta, between the tables' eta nodes and near eta = 1 (where the Fresnel
// transmittance at grazing angles changes fastest: dipole_cache.cpp, eta_at_node), against the
// reference renderer, for a medium of about a millimetre's mean free path and a dense one: within
// the 3% bound everywhere. With nodes evenly in eta (1, 1.2, ..., 2) the sphere's error was 6.1%
// at eta 1.05 and the bunny's 4.8% at 1.1 (docs/models.md).
TEST(DipoleCache, SingleScatteringBetweenTheEtaNodes) {
    for (const auto& [name, scene] : {CacheCase{"sphere", sphere_scene()}, CacheCase{"bunny", small_bunny()}}) {
        const RayScene rays(scene);
        const auto pixels = visible_pixels(scene, rays);
        const RenderOptions opt = cache_test_options();
        const ShadingCache cache(scene, rays, pixels, DipoleMaterial{}, opt);
        for (const double sigma : {1.0, 20.0}) {
            double worst = 0, worst_eta = 0;
            // Near 1, then halfway between the nodes in sqrt(eta - 1) (1 + 0.1^2, 0.3^2, ...).
            for (const double eta : {1.002, 1.02, 1.05, 1.01, 1.09, 1.1, 1.25, 1.49, 1.81}) {
                const DipoleMaterial m = single_only(eta, {sigma, 2 * sigma, 4 * sigma}, {0.01, 0.02, 0.05});
                const double err = rms_relative(cache.image(m), render(scene, rays, m, opt), pixels);
                EXPECT_LT(err, kSingleTolerance) << name << " sigma_s " << sigma << " eta " << eta;
                if (err > worst) worst = err, worst_eta = eta;
            }
            std::printf("%s, sigma_s %g: worst single-scattering RMS relative error between the eta nodes %.4f (eta %.3f)\n",
                        name, sigma, worst, worst_eta);
        }
    }
}

// Ambient light on the fit path against the reference renderer: the same bound as multiple
// scattering (the only component it reaches), with the lights and alone, on the sphere (nothing
// occluded) and the bunny (its folds occlude), at random materials; and a candidate's own ambient
// radiance (a fit's) against a scene that holds it.
TEST(DipoleCache, MatchesTheReferenceRendererUnderAmbientLight) {
    for (const auto& [name, lit_scene] : {CacheCase{"sphere", sphere_scene()}, CacheCase{"bunny", small_bunny()}}) {
        for (bool lights : {true, false}) {
            Scene scene = lit_scene;
            if (!lights) scene.lights.clear();
            const Rgb la = lights ? Rgb(0.02, 0.015, 0.01) : Rgb(0.3, 0.2, 0.1);
            scene.ambient = la;
            const RayScene rays(scene);
            const auto pixels = visible_pixels(scene, rays);
            const RenderOptions opt = cache_test_options();
            const ShadingCache cache(scene, rays, pixels, DipoleMaterial{}, opt);
            Scene dark = scene;  // a cache built for a fit (--fit-ambient) of a scene without ambient
            dark.ambient = Rgb();
            RenderOptions fit_opt = opt;
            fit_opt.ambient_terms = true;
            const ShadingCache fit_cache(dark, rays, pixels, DipoleMaterial{}, fit_opt);
            Rng rng(11, 0, 0, 0);
            for (int trial = 0; trial < 4; ++trial) {
                DipoleMaterial m = random_material(rng);
                m.single = m.specular = false;
                m.diffuse_entry = trial == 3;
                const Image want = render(scene, rays, m, opt);
                const double err = rms_relative(cache.image(m), want, pixels);
                EXPECT_LT(err, 0.005) << name << (lights ? " lit" : " ambient only") << " trial " << trial;
                EXPECT_LT(rms_relative(fit_cache.image(m, &la), want, pixels), 0.005) << name << " fit cache";
                std::printf("%s, %s, trial %d: RMS relative error %.4f\n", name, lights ? "lit" : "ambient only", trial,
                            err);
            }
        }
    }
}

// Determinism: the set-up's parallel parts (cut binning, single-scattering tables, their
// compaction) give bit for bit the same tables at 1 and 2 threads, so the same images; on the
// sphere (lights of two colours: per-light tables) and the bunny (one chromaticity: lights together).
TEST(DipoleCache, SetUpIsTheSameWhateverTheThreadCount) {
    for (const auto& [name, scene] : {CacheCase{"sphere", sphere_scene()}, CacheCase{"bunny", small_bunny()}}) {
        const RayScene rays(scene);
        const auto pixels = visible_pixels(scene, rays);
        RenderOptions opt;
        opt.dipole.spacing_mm = 1.0;
        Rng rng(11, 0, 0, 0);
        const DipoleMaterial m = random_material(rng);
        Image one, two;
        {
            const ThreadLimit limit(1);
            one = ShadingCache(scene, rays, pixels, DipoleMaterial{}, opt).image(m);
        }
        {
            const ThreadLimit limit(2);
            two = ShadingCache(scene, rays, pixels, DipoleMaterial{}, opt).image(m);
        }
        double sum = 0;
        for (std::uint32_t p : pixels) {
            for (int c = 0; c < 3; ++c) EXPECT_EQ(one.at(p)[c], two.at(p)[c]) << name << " pixel " << p;
            sum += one.at(p).r + one.at(p).g + one.at(p).b;
        }
        EXPECT_GT(sum, 0) << name;
    }
}

// The fit path's image of a material straight from a DipoleCache (exposure applied).
static Image cache_image(const DipoleCache& c, const Scene& scene, std::span<const std::uint32_t> pixels,
                         const DipoleMaterial& m) {
    std::vector<Rgb> out(pixels.size());
    c.shade(m, *c.prepare(m), 0, out);
    Image im(scene.camera.width, scene.camera.height);
    for (std::size_t k = 0; k < pixels.size(); ++k) im.set(pixels[k], out[k] * scene.exposure);
    return im;
}

// `cache`, set up on two threads, against the same set-up on one: the same bits.
static void expect_same_bits_with_one_thread(const DipoleCache& cache, const Scene& scene, const RayScene& rays,
                                             std::span<const std::uint32_t> pixels, const RenderOptions& opt,
                                             const DipoleMaterial& m, const char* name) {
    const Image two = cache_image(cache, scene, pixels, m);
    const ThreadLimit limit(1);
    const Image one = cache_image(DipoleCache(scene, rays, pixels, 1, opt.dipole, opt.dipole_cache), scene, pixels, m);
    for (std::uint32_t p : pixels)
        for (int c = 0; c < 3; ++c) ASSERT_EQ(one.at(p)[c], two.at(p)[c]) << name << " pixel " << p;
}

// Multiple scattering alone of m (its other components off) from two caches `a` and `b`: the RMS
// relative error of each against the reference renderer, and of a against b.
static std::array<double, 3> multiple_scattering_errors(const DipoleCache& a, const DipoleCache& b, const Scene& scene,
                                                        const RayScene& rays, std::span<const std::uint32_t> pixels,
                                                        const RenderOptions& opt, DipoleMaterial m) {
    m.single = m.specular = false;
    const Image want = render(scene, rays, m, opt), image_a = cache_image(a, scene, pixels, m),
                image_b = cache_image(b, scene, pixels, m);
    return {rms_relative(image_a, want, pixels), rms_relative(image_b, want, pixels),
            rms_relative(image_a, image_b, pixels)};
}

// Records sharing one octree descent (DipoleCacheOptions::cut_group_radius), at a size where
// neighbours are close enough to share (64 x 64 with 2 mm point spacing: the pixels under a
// spacing on the sphere, about two on the bunny): far fewer descents than records, and multiple
// scattering within the bound of MatchesTheReferenceRendererAcrossTheBounds against the reference
// renderer at random materials, as close to it as with a cut per record (within a tenth of that
// bound: the shared cut refines each record's own); the same bits with one thread as with two.
TEST(DipoleCache, SharedCutDescentsMatchTheReferenceRenderer) {
    Scene sphere = sphere_scene(), bunny = small_bunny();
    sphere.camera.width = sphere.camera.height = 64;
    bunny.camera.width = bunny.camera.height = 64;
    for (const auto& [name, scene] : {CacheCase{"sphere", sphere}, CacheCase{"bunny", bunny}}) {
        const RayScene rays(scene);
        const auto pixels = visible_pixels(scene, rays);
        RenderOptions opt = cache_test_options();
        opt.dipole.spacing_mm = 2.0;
        const DipoleCache shared(scene, rays, pixels, 1, opt.dipole, opt.dipole_cache);
        DipoleCacheOptions own_cuts = opt.dipole_cache;
        own_cuts.cut_group_radius = 0;
        const DipoleCache own(scene, rays, pixels, 1, opt.dipole, own_cuts);
        std::printf("%s: %zu descents for %zu records (%zu with a cut each)\n", name, shared.cut_groups(),
                    pixels.size(), own.cut_groups());
        EXPECT_EQ(own.cut_groups(), pixels.size()) << name;
        EXPECT_LT(shared.cut_groups(), pixels.size() / 2) << name;
        Rng rng(17, 0, 0, 0);
        expect_same_bits_with_one_thread(shared, scene, rays, pixels, opt, random_material(rng), name);
        for (int trial = 0; trial < 3; ++trial) {
            const auto [err_shared, err_own, apart] =
                multiple_scattering_errors(shared, own, scene, rays, pixels, opt, random_material(rng));
            std::printf("%s trial %d: multiple scattering against the reference %.2e shared, %.2e own; %.2e apart\n",
                        name, trial, err_shared, err_own, apart);
            EXPECT_LT(err_shared, 0.005) << name << " trial " << trial;
            EXPECT_LT(apart, 5e-4) << name << " trial " << trial;
        }
    }
}

}  // namespace matfit

namespace matfit {

// Multiple scattering's far field shared between neighbouring pixels
// (DipoleCacheOptions::shared_bins_radius), at sizes where the pixels are finer than the irradiance
// points, as a photograph's are under the fit's 1 mm points from 512 x 512 up (the sphere at 96 x
// 96 and the bunny at 128 x 128, with 2 and 4 mm points): most records share; multiple scattering
// within the bound of MatchesTheReferenceRendererAcrossTheBounds against the reference renderer
// at random materials, and close to the tables binned whole record by record.
TEST(DipoleCache, FarFieldSharedBetweenFinePixels) {
    Scene sphere = sphere_scene(), bunny = small_bunny();
    sphere.camera.width = sphere.camera.height = 96;
    bunny.camera.width = bunny.camera.height = 128;
    for (const auto& [name, scene, spacing] : {std::tuple{"sphere", sphere, 2.0}, std::tuple{"bunny", bunny, 4.0}}) {
        const RayScene rays(scene);
        const auto pixels = visible_pixels(scene, rays);
        RenderOptions opt = cache_test_options();
        opt.dipole.spacing_mm = spacing;
        const DipoleCache shared(scene, rays, pixels, 1, opt.dipole, opt.dipole_cache);
        DipoleCacheOptions whole = opt.dipole_cache;
        whole.shared_bins_radius = 0;
        const DipoleCache own(scene, rays, pixels, 1, opt.dipole, whole);
        std::printf("%s: %zu of %zu records share their neighbours' far field\n", name, shared.shared_bin_records(),
                    pixels.size());
        EXPECT_EQ(own.shared_bin_records(), 0u) << name;
        EXPECT_GT(shared.shared_bin_records(), pixels.size() / 3) << name;
        Rng rng(23, 0, 0, 0);
        expect_same_bits_with_one_thread(shared, scene, rays, pixels, opt, random_material(rng), name);
        double worst_shared = 0, worst_own = 0, worst_apart = 0;
        for (int trial = 0; trial < 6; ++trial) {
            const auto [err_shared, err_own, apart] =
                multiple_scattering_errors(shared, own, scene, rays, pixels, opt, random_material(rng));
            worst_shared = std::max(worst_shared, err_shared);
            worst_own = std::max(worst_own, err_own);
            worst_apart = std::max(worst_apart, apart);
            EXPECT_LT(err_shared, 0.005) << name << " trial " << trial;
            // Within a tenth of that bound of the whole-cut tables.
            EXPECT_LT(apart, 5e-4) << name << " trial " << trial;
        }
        std::printf("%s: multiple scattering's worst RMS relative error against the reference %.2e shared, %.2e "
                    "binned whole; %.2e apart\n",
                    name, worst_shared, worst_own, worst_apart);
    }
}

}  // namespace matfit

namespace matfit {

// Single scattering's tables predicted node by node from the neighbouring pixels' where those
// agree (DipoleCacheOptions::shared_single), where pixels are as fine as a 1024 x 1024 photograph's
// of the bunny (most records predict): single scattering alone within the bounds of
// MatchesTheReferenceRendererAcrossTheBounds against the reference renderer at random materials,
// no more than 0.1% (RMS, relative) further from it than the tables traced record by record, and
// within a fifth of that bound of them (their coarse-to-fine tracing is itself up to 0.24% from
// tracing every node, docs/performance-history.md); the same bits with one thread as with two.
TEST(DipoleCache, SingleScatteringPredictedBetweenFinePixels) {
    // Pixels 0.2 mm apart, as the bunny's at 1024 x 1024: narrow views of each, the sphere's across
    // its rim.
    Scene sphere = sphere_scene(), bunny = small_bunny();
    sphere.camera.width = sphere.camera.height = 96;
    sphere.camera.fov_y_deg = 13.7;
    sphere.camera.look_at = {14, 6, 0};
    bunny.camera.width = bunny.camera.height = 96;
    bunny.camera.fov_y_deg = 2.25;
    for (const auto& [name, scene] : {CacheCase{"sphere", sphere}, CacheCase{"bunny", bunny}}) {
        const RayScene rays(scene);
        const auto pixels = visible_pixels(scene, rays);
        const RenderOptions opt = cache_test_options();  // 1 mm points: five pixels to a spacing
        const DipoleCache predicted(scene, rays, pixels, 1, opt.dipole, opt.dipole_cache);
        DipoleCacheOptions traced_options = opt.dipole_cache;
        traced_options.shared_single = false;
        const DipoleCache traced(scene, rays, pixels, 1, opt.dipole, traced_options);
        const std::size_t nodes =
            pixels.size() * scene.lights.size() *
            static_cast<std::size_t>(opt.dipole_cache.eta_nodes * (opt.dipole_cache.distance_nodes + 1));
        std::printf("%s: %zu of %zu records predict, %zu of %zu nodes predicted\n", name,
                    predicted.predicted_single_records(), pixels.size(), predicted.predicted_single_nodes(), nodes);
        EXPECT_EQ(traced.predicted_single_records(), 0u) << name;
        EXPECT_GT(predicted.predicted_single_records(), pixels.size() / 3) << name;
        EXPECT_GT(predicted.predicted_single_nodes(), nodes / 5) << name;
        Rng rng(29, 0, 0, 0);
        expect_same_bits_with_one_thread(predicted, scene, rays, pixels, opt, random_material(rng), name);
        double worst_predicted = 0, worst_traced = 0, worst_apart = 0;
        for (int trial = 0; trial < 4; ++trial) {
            DipoleMaterial m = random_material(rng);
            m.multiple = m.specular = false;
            const Image want = render(scene, rays, m, opt), image_p = cache_image(predicted, scene, pixels, m),
                        image_t = cache_image(traced, scene, pixels, m);
            const double err_p = rms_relative(image_p, want, pixels), err_t = rms_relative(image_t, want, pixels),
                         apart = rms_relative(image_p, image_t, pixels);
            worst_predicted = std::max(worst_predicted, err_p);
            worst_traced = std::max(worst_traced, err_t);
            worst_apart = std::max(worst_apart, apart);
            EXPECT_LT(err_p, clear_medium(m) ? kClearMediumTolerance : kSingleTolerance) << name << " trial " << trial;
            EXPECT_LT(err_p, err_t + 1e-3) << name << " trial " << trial;
            EXPECT_LT(apart, 0.2 * kSingleTolerance) << name << " trial " << trial;
        }
        std::printf("%s: single scattering's worst RMS relative error against the reference %.2e predicted, %.2e "
                    "traced; %.2e apart\n",
                    name, worst_predicted, worst_traced, worst_apart);
    }
}

}  // namespace matfit
