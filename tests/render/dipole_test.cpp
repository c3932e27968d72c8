#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <utility>

#include "matfit/core/error.h"
#include "matfit/core/rng.h"
#include "matfit/render/ambient.h"
#include "matfit/render/dipole.h"
#include "matfit/render/material_io.h"
#include "matfit/render/presets.h"
#include "matfit/scene/scene_io.h"
#include "test_util.h"

namespace matfit {

static Scene lit_sphere(double radius_mm) {
    Scene s;
    s.camera.eye = {0, 0, 4 * radius_mm};
    s.camera.look_at = {0, 0, 0};
    s.camera.width = s.camera.height = 16;
    s.shapes.push_back(Sphere{{0, 0, 0}, radius_mm});
    s.lights.push_back(PointLight{{3 * radius_mm, 2 * radius_mm, 3 * radius_mm}, Rgb(100, 100, 100)});
    s.lights.push_back(DirectionalLight{{-1, 0, -0.3}, Rgb(0.2, 0.2, 0.2)});
    return s;
}

static DipoleMaterial marble() {
    DipoleMaterial m;
    m.sigma_s = Rgb(2.19, 2.62, 3.00);
    m.sigma_a = Rgb(0.0021, 0.0041, 0.0071);
    m.eta = 1.5;
    m.g = 0.5;
    m.specular = false;
    m.single = false;  // these tests are about the multiple-scattering sum
    return m;
}

// Probe points: the sphere's surface seen from directions spread over the camera's hemisphere.
static std::vector<SurfaceHit> probes(const RayScene& rays, double radius, int n) {
    std::vector<SurfaceHit> out;
    for (int i = 0; i < n; ++i) {
        const double z = 0.05 + 0.9 * (i + 0.5) / n, phi = 2.399963 * i, r = std::sqrt(1 - z * z);
        const Vec3 dir(r * std::cos(phi), r * std::sin(phi), z);
        auto h = rays.intersect(Ray{dir * (3 * radius), -dir});
        if (h) out.push_back(*h);
    }
    return out;
}

// The dipole renderer at `spacing` over probes(rays, radius, n), seen from the camera.
static std::vector<Rgb> shade_probes(const Scene& s, const RayScene& rays, const DipoleMaterial& m, double spacing,
                                     const DipoleOptions& o, double radius, int n) {
    DipoleRenderer r(s, rays, spacing, o);
    r.set_material(m);
    std::vector<Rgb> out;
    for (const auto& hit : probes(rays, radius, n)) out.push_back(r.shade(hit, normalize(s.camera.eye - hit.position)));
    return out;
}

static double rms_relative(const std::vector<Rgb>& a, const std::vector<Rgb>& b) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            num += (a[i][c] - b[i][c]) * (a[i][c] - b[i][c]);
            den += b[i][c] * b[i][c];
        }
    return std::sqrt(num / den);
}

TEST(DipoleHierarchy, MatchesBruteForceOnAnAnalyticSphere) {
    const Scene s = lit_sphere(20);
    const RayScene rays(s);
    DipoleOptions hier, brute;
    brute.max_solid_angle = 0;
    const DipoleMaterial m = marble();
    const double h = dipole_spacing(m, s.unit_mm, hier);
    DipoleRenderer a(s, rays, h, hier), b(s, rays, h, brute);
    a.set_material(m);
    b.set_material(m);
    std::vector<Rgb> fast, ref;
    for (const auto& hit : probes(rays, 20, 200)) {
        fast.push_back(a.shade(hit, normalize(s.camera.eye - hit.position)));
        ref.push_back(b.shade(hit, normalize(s.camera.eye - hit.position)));
    }
    ASSERT_GT(ref.size(), 150u);
    EXPECT_LT(rms_relative(fast, ref), 0.01);
}

TEST(DipoleHierarchy, MatchesBruteForceOnTheBunnyMesh) {
    const Scene s = load_scene(std::string(MATFIT_SOURCE_DIR) + "/scenes/bunny/scene.json");
    const RayScene rays(s);
    DipoleOptions hier, brute;
    brute.max_solid_angle = 0;
    DipoleMaterial m = marble();
    m.sigma_a = Rgb(0.05, 0.1, 0.2);   // shorter diffusion length: exercises both near and far field
    const double h = 2.0 / s.unit_mm;  // 2 mm
    DipoleRenderer a(s, rays, h, hier), b(s, rays, h, brute);
    a.set_material(m);
    b.set_material(m);
    const CameraFrame f = camera_frame(s.camera);
    std::vector<Rgb> fast, ref;
    for (int y = 8; y < s.camera.height; y += 16)
        for (int x = 8; x < s.camera.width; x += 16) {
            const Ray ray = camera_ray(s.camera, f, x + 0.5, y + 0.5);
            if (auto hit = rays.intersect(ray)) {
                fast.push_back(a.shade(*hit, -ray.direction));
                ref.push_back(b.shade(*hit, -ray.direction));
            }
        }
    ASSERT_GT(ref.size(), 60u);
    EXPECT_LT(rms_relative(fast, ref), 0.01);
}

TEST(DipoleHierarchy, ConvergesAsTheSpacingShrinks) {
    // Brute-force sums at spacings h, h/2 against a fine reference at h/4: the error falls.
    const Scene s = lit_sphere(10);
    const RayScene rays(s);
    DipoleOptions brute;
    brute.max_solid_angle = 0;
    DipoleMaterial m = marble();
    m.sigma_a = Rgb(0.2, 0.3, 0.5);  // diffusion length ~1 mm: the spacing matters
    const double h = 1.6;
    auto shade_all = [&](double spacing) { return shade_probes(s, rays, m, spacing, brute, 10, 60); };
    const auto fine = shade_all(h / 4), mid = shade_all(h / 2), coarse = shade_all(h);
    const double e_coarse = rms_relative(coarse, fine), e_mid = rms_relative(mid, fine);
    EXPECT_LT(e_mid, e_coarse);
    EXPECT_LT(e_mid, 0.02);
}

TEST(DipoleHierarchy, TheFitsFixedSpacingHoldsAcrossTheSearchBounds) {
    // A fit shares one point set (1 mm) among candidates whose 1/sigma'_t runs from 0.01 mm to
    // 100 mm. Against 0.25 mm points, at the corners of the search box and for marble.
    const Scene s = lit_sphere(10);
    const RayScene rays(s);
    DipoleOptions o;
    struct Medium {
        Rgb sigma_s, sigma_a;
    };
    for (const Medium& med : {Medium{{100, 50, 20}, {10, 1, 0.1}},             // opaque: 1/sigma'_t 0.01-0.05 mm
                              Medium{{0.05, 0.02, 0.01}, {1e-4, 1e-3, 1e-2}},  // clear: 1/sigma'_t 20-100 mm
                              Medium{{2.19, 2.62, 3.0}, {0.0021, 0.0041, 0.0071}}}) {
        DipoleMaterial m = marble();
        m.g = 0;
        m.sigma_s = med.sigma_s;
        m.sigma_a = med.sigma_a;
        auto shade_all = [&](double spacing) { return shade_probes(s, rays, m, spacing, o, 10, 80); };
        EXPECT_LT(rms_relative(shade_all(1.0), shade_all(0.25)), 0.01)
            << "sigma_s " << med.sigma_s.r << " sigma_a " << med.sigma_a.r;
    }
}

// Ambient light on a convex object (nothing occludes): every point's irradiance is the same,
// La 2 pi int_0^1 Ft(eta, mu) mu dmu, so the radiance is Ft(eta, cos_o) / pi Rd_total times it
// (eq. 5 with a constant E). The integral here by Simpson's rule on 20,000 intervals, not by the
// renderer's bins; both entry conventions, a lit and an unlit scene (the lights add on top).
TEST(DipoleRenderer, AmbientLightOnAConvexObjectMatchesTheClosedForm) {
    for (bool diffuse_entry : {false, true}) {
        Scene s = lit_sphere(10);
        s.lights.clear();
        s.ambient = Rgb(0.3, 0.2, 0.1);
        const RayScene rays(s);
        DipoleMaterial m = marble();
        m.diffuse_entry = diffuse_entry;
        const int n = 20000;
        double integral = 0;  // int_0^1 Ft mu dmu
        for (int k = 0; k <= n; ++k) {
            const double mu = double(k) / n, w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
            integral += w * (diffuse_entry ? 1.0 : fresnel_ft(m.eta, mu)) * mu / (3.0 * n);
        }
        DipoleOptions o;
        DipoleRenderer r(s, rays, 0.5, o);
        r.set_material(m);
        for (const auto& hit : probes(rays, 10, 20)) {
            const Vec3 to_eye = normalize(s.camera.eye - hit.position);
            const Rgb got = r.shade(hit, to_eye);
            double scale = fresnel_ft(m.eta, dot(hit.normal, to_eye)) / kPi;
            if (diffuse_entry) scale *= 1 - diffuse_fresnel_reflectance(m.eta);
            for (int c = 0; c < 3; ++c) {
                const RadialProfile p(m.sigma_s[c], m.sigma_a[c], m.g, m.eta);
                const double want = scale * p.rd_total() * s.ambient[c] * 2 * kPi * integral;
                EXPECT_NEAR(got[c], want, 1e-6 * want) << "channel " << c << " diffuse entry " << diffuse_entry;
            }
        }
    }
}

// Ambient light where the object occludes itself: a concave fold (the bunny's) receives less, and
// the renderer's answer is the sum over points of what each receives. Against that sum computed
// here from the points' own occlusion, with no renderer code: every point's binned integral is at
// most the unoccluded pi, some are below it, and the brute-force sum (no hierarchy) matches.
TEST(DipoleRenderer, AmbientOcclusionDarkensAConcaveObject) {
    Scene s = load_scene(std::string(MATFIT_SOURCE_DIR) + "/scenes/bunny/scene.json");
    const RayScene rays(s);
    const IrradiancePoints pts = sample_irradiance_points(s, rays, 2.0 / s.unit_mm, 1'000'000, 32);
    ASSERT_EQ(pts.ambient.size(), pts.size());
    std::size_t occluded = 0;
    for (const auto& bins : pts.ambient) {
        double total = 0;
        for (int b = 0; b < kAmbientBins; ++b) {
            EXPECT_GE(bins[b], -1e-6);
            total += bins[b];
        }
        EXPECT_LE(total, kPi * (1 + 1e-6));
        if (total < 0.9 * kPi) ++occluded;
    }
    EXPECT_GT(occluded, pts.size() / 50) << "the bunny's folds should hide some of the sky from some points";
    EXPECT_LT(occluded, pts.size() / 2);
    // point_irradiance: the lights' part plus La times the transmitted ambient integral.
    const Rgb la(0.5, 0.5, 0.5);
    const auto with = point_irradiance(pts, 1.4, false, la), without = point_irradiance(pts, 1.4, false);
    const auto mean = ambient_bin_means([](double mu) { return fresnel_ft(1.4, mu); });
    for (std::size_t i = 0; i < pts.size(); i += 97) {
        double want = 0;
        for (int b = 0; b < kAmbientBins; ++b) want += pts.ambient[i][b] * mean[b];
        EXPECT_NEAR(with[i].g - without[i].g, 0.5 * want, 1e-12);
    }
}

TEST(DipoleHierarchy, EveryPointIsInExactlyOneLeafAndAggregatesAddUp) {
    const Scene s = lit_sphere(5);
    const RayScene rays(s);
    const IrradiancePoints pts = sample_irradiance_points(s, rays, 0.5, 1'000'000);
    double area = 0;
    for (double a : pts.area) area += a;
    EXPECT_NEAR(area, 4 * kPi * 25, 1e-9 * area);
    IrradianceOctree tree(pts);
    const std::vector<Rgb> e = point_irradiance(pts, 1.3, false);
    tree.set_irradiance(e);
    Rgb total;
    for (std::size_t i = 0; i < e.size(); ++i) total += e[i] * pts.area[i];
    EXPECT_NEAR(tree.nodes()[0].irradiance_area.g, total.g, 1e-9 * total.g);
    EXPECT_NEAR(tree.nodes()[0].area, area, 1e-9 * area);
    std::size_t in_leaves = 0;
    for (const auto& n : tree.nodes())
        if (n.child_count == 0) in_leaves += n.point_count;
    EXPECT_EQ(in_leaves, pts.size());
}

// A cut group's descent bounded by a reach (the fit path's near fields, DipoleCache): the entries
// within the reach of the group's centre are those of the whole cut, in the same order, and the
// bounded descent reports fewer in all.
TEST(DipoleHierarchy, ABoundedDescentKeepsTheWholeCutsEntriesWithinItsReach) {
    const Scene s = lit_sphere(5);
    const RayScene rays(s);
    const IrradiancePoints pts = sample_irradiance_points(s, rays, 0.25, 1'000'000);
    const IrradianceOctree tree(pts);
    auto centroid = [](const IrradianceOctree::Node& n) -> const Vec3& { return n.area_centroid; };
    Rng rng(5, 0, 0, 0);
    for (int trial = 0; trial < 20; ++trial) {
        const double u = rng.uniform(-1, 1), phi = rng.uniform(0, 2 * kPi), radius = rng.uniform(0, 0.5);
        const double reach = rng.uniform(0.5, 4);
        const Vec3 c = 5 * Vec3(std::sqrt(1 - u * u) * std::cos(phi), std::sqrt(1 - u * u) * std::sin(phi), u);
        using Entry = std::pair<bool, std::uint32_t>;  // (node, id)
        auto collect = [&](double bound, bool within) {
            std::vector<Entry> out;
            auto keep = [&](const Vec3& p) { return !within || length(p - c) < reach; };
            tree.visit_cut_group(
                c, radius, 0.02, centroid,
                [&](std::uint32_t n, double) {
                    if (keep(tree.nodes()[n].area_centroid)) out.emplace_back(true, n);
                },
                [&](std::uint32_t k, double) {
                    if (keep(tree.leaf_positions()[k])) out.emplace_back(false, k);
                },
                bound);
            return out;
        };
        const auto whole = collect(std::numeric_limits<double>::infinity(), true);
        EXPECT_EQ(collect(reach, true), whole) << "trial " << trial;
        EXPECT_LT(collect(reach, false).size(), collect(std::numeric_limits<double>::infinity(), false).size());
        EXPECT_FALSE(whole.empty());
    }
}

TEST(DipoleMaterialIo, PresetsWithOverridesAndReducedScattering) {
    ASSERT_EQ(jensen2001_presets().size(), 12u);
    auto m = std::get<DipoleMaterial>(load_material(R"({"preset": "marble"})"));
    EXPECT_EQ(m.eta, 1.3);
    EXPECT_EQ(m.sigma_s.r, 2.19);  // g = 0: sigma_s = sigma_s'
    EXPECT_EQ(m.sigma_a.b, 0.0071);
    m = std::get<DipoleMaterial>(load_material(R"({"preset": "Marble", "g": 0.5, "eta": 1.5})"));
    EXPECT_NEAR(m.sigma_s.r, 4.38, 1e-12);  // the measured sigma_s' is kept
    m = std::get<DipoleMaterial>(load_material(
        R"({"model": "dipole", "eta": 1.5, "g": 0.5, "sigma_s_prime": [1, 2, 3], "sigma_a": [0.1, 0.1, 0.1], "b_deg": 20,
            "components": ["multiple"], "entry_transmission": "diffuse"})"));
    EXPECT_NEAR(m.sigma_s.b, 6, 1e-12);
    EXPECT_FALSE(m.specular);
    EXPECT_TRUE(m.diffuse_entry);
    // Written and read back.
    const auto back = std::get<DipoleMaterial>(parse_material(material_to_json(m), "x"));
    EXPECT_EQ(back.sigma_s.b, m.sigma_s.b);
    EXPECT_EQ(back.diffuse_entry, true);
}

TEST(DipoleMaterialIo, ErrorsNameTheField) {
    EXPECT_EQ(testing::message_of<InputError>([] { load_material(R"({"preset": "marbel"})"); }),
              "--material: preset: unknown preset 'marbel' (see matfit presets); did you mean 'marble'?");
    EXPECT_EQ(testing::message_of<InputError>([] { load_material(R"({"preset": "marble", "g": 1})"); }),
              "--material: g: expected a mean cosine in (-1, 1)");
    EXPECT_EQ(testing::message_of<InputError>([] { load_material(R"({"preset": "marble", "eta": 0.9})"); }),
              "--material: eta: expected a relative index of refraction in [1, 3]");
    EXPECT_EQ(testing::message_of<InputError>([] { load_material(R"({"preset": "marble", "sigma_s": [1, 0, 1]})"); }),
              "--material: sigma_s: expected values > 0 (per mm)");
    EXPECT_EQ(testing::message_of<InputError>([] { load_material(R"({"preset": "marble", "sigmaA": [1, 1, 1]})"); }),
              "--material: unknown field 'sigmaA'; did you mean 'sigma_a'?");
    EXPECT_EQ(testing::message_of<InputError>([] { load_material(R"({"preset": "marble", "components": ["glow"]})"); }),
              "--material: components: unknown component 'glow' (expected multiple, single, specular)");
    EXPECT_EQ(testing::message_of<InputError>([] { load_material(R"({"preset": "marble", "components": []})"); }),
              "--material: components: expected at least one component");
}

}  // namespace matfit
