#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "matfit/render/bssrdf.h"
#include "matfit/render/single_scatter.h"

namespace matfit {

// A square of half-size `half` at z = 0 facing +z: with mean free paths far below `half`, a
// semi-infinite medium for single scattering (rays towards the light always find the top face).
static Scene slab(double half, const Vec3& light_dir) {
    Scene s;
    TriangleMesh m;
    m.positions = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
    m.normals.assign(4, Vec3(0, 0, 1));
    m.indices = {0, 1, 2, 0, 2, 3};
    s.shapes.push_back(m);
    s.lights.push_back(DirectionalLight{-light_dir, Rgb(1.0, 0.5, 2.0)});
    return s;
}

TEST(Refraction, SnellsLawAndTotalInternalReflection) {
    const Vec3 n(0, 0, 1);
    const double theta = radians(50);
    const Vec3 d(std::sin(theta), 0, -std::cos(theta));
    const auto t = refract(d, n, 1.5);
    ASSERT_TRUE(t);
    EXPECT_NEAR(std::sin(theta) / 1.5, t->x, 1e-12);  // n1 sin(theta_i) = n2 sin(theta_t)
    EXPECT_LT(t->z, 0);
    EXPECT_NEAR(1.0, length(*t), 1e-12);
    // From glass to air beyond the critical angle asin(1/1.5) = 41.8 deg: no transmission.
    EXPECT_FALSE(refract(d, n, 1 / 1.5));
    // The refracted distance of Jensen 2001 is the flat-surface path length: depth / cos(theta_t).
    const double depth = 2.0, s_i = depth / std::cos(theta);
    EXPECT_NEAR(depth / -t->z, refracted_distance(s_i, std::cos(theta), 1.5), 1e-12);
}

// Hanrahan & Krueger 1993 (eq. 21), single scattering from a semi-infinite homogeneous medium under
// collimated light of irradiance E: L = (sigma_s / sigma_t) Ft(theta_i) Ft(theta_o) p(cos)
// cos(theta'_i) / (cos(theta'_i) + cos(theta'_o)) E, with refracted angles theta'.
TEST(SingleScattering, MatchesHanrahanKruegerOnASemiInfiniteSlab) {
    struct Case {
        double theta_i, phi_i, theta_o, eta, g;
    };
    for (const Case k : {Case{0, 0, 0, 1.3, 0}, Case{30, 0, 45, 1.5, 0.4}, Case{60, 90, 20, 1.3, -0.3},
                         Case{45, 180, 60, 1.2, 0.8}, Case{10, 45, 75, 1.8, 0.2}}) {
        const double ti = radians(k.theta_i), pi_ = radians(k.phi_i), to = radians(k.theta_o);
        const Vec3 to_light(std::sin(ti) * std::cos(pi_), std::sin(ti) * std::sin(pi_), std::cos(ti));
        const Vec3 to_eye(std::sin(to), 0, std::cos(to));
        const Scene s = slab(50, to_light);
        const RayScene rays(s);
        const auto hit = rays.intersect(Ray{Vec3(0.3, -0.2, 0) + 5.0 * to_eye, -to_eye});
        ASSERT_TRUE(hit);
        DipoleMaterial m;
        m.eta = k.eta;
        m.g = k.g;
        m.sigma_s = Rgb(2.0, 7.0, 0.8);
        m.sigma_a = Rgb(0.5, 0.01, 1.5);
        const Rgb got = single_scattering(s, rays, *hit, to_eye, m, {.samples = 64});

        const double ti_t = std::asin(std::sin(ti) / k.eta), to_t = std::asin(std::sin(to) / k.eta);
        // Inside: the light travels away from its azimuth and down; the scattered light goes to the eye.
        const double cos_phase = -std::sin(ti_t) * std::sin(to_t) * std::cos(pi_) - std::cos(ti_t) * std::cos(to_t);
        const double geo = std::cos(ti_t) / (std::cos(ti_t) + std::cos(to_t));
        const double fresnel = fresnel_ft(k.eta, std::cos(ti)) * fresnel_ft(k.eta, std::cos(to));
        const Rgb e(1.0, 0.5, 2.0);
        for (int c = 0; c < 3; ++c) {
            const double albedo = m.sigma_s[c] / (m.sigma_s[c] + m.sigma_a[c]);
            const double want = albedo * fresnel * henyey_greenstein(cos_phase, k.g) * geo * e[c];
            EXPECT_NEAR(want, got[c], 0.01 * want)
                << "theta_i " << k.theta_i << " phi_i " << k.phi_i << " theta_o " << k.theta_o << " channel " << c;
        }
    }
}

TEST(SingleScattering, ThinSlabLosesWhatPassesThrough) {
    // A slab 0.2 mean free paths thick (a second face below): paths beyond it leave the medium, so
    // the result is below the semi-infinite one, by about the fraction exp(-sigma_t s) reaching the
    // bottom face along the view ray.
    const Vec3 up(0, 0, 1);
    Scene s = slab(50, up);
    TriangleMesh bottom = std::get<TriangleMesh>(s.shapes[0]);
    for (auto& p : bottom.positions) p.z = -0.1;
    for (auto& nrm : bottom.normals) nrm = Vec3(0, 0, -1);
    bottom.indices = {0, 2, 1, 0, 3, 2};
    Scene thick = s;
    s.shapes.push_back(bottom);
    const RayScene thin_rays(s), thick_rays(thick);
    DipoleMaterial m;
    m.sigma_s = Rgb(1.5, 1.5, 1.5);
    m.sigma_a = Rgb(0.5, 0.5, 0.5);
    const Ray view{Vec3(0, 0, 5), Vec3(0, 0, -1)};
    const Rgb thin = single_scattering(s, thin_rays, *thin_rays.intersect(view), up, m, {.samples = 256});
    const Rgb semi = single_scattering(thick, thick_rays, *thick_rays.intersect(view), up, m, {.samples = 256});
    // Normal incidence and view: L(depth D) = L_inf (1 - exp(-2 sigma_t D)).
    EXPECT_NEAR(semi.r * (1 - std::exp(-2 * 2.0 * 0.1)), thin.r, 0.01 * semi.r);
}

// TriangleVisibility against shadow rays traced from random points of each triangle it decides: a
// plane of 3,200 triangles (edges 0.5, diagonals 0.71) under a point light, a sphere casting a
// shadow of radius about 2.9 on it (some 200 triangles). Every point of a triangle called lit is lit, every point of
// one called shadowed is shadowed; the undecided (mixed) ones are the few along the shadow's edge;
// a spacing finer than an eighth of the triangles decides none (they are traced).
TEST(TriangleVisibility, AgreesWithShadowRaysEverywhereOnTheTrianglesItDecides) {
    Scene s;
    TriangleMesh plane;
    const int n = 40;
    const double half = 10, step = 2 * half / n;
    for (int y = 0; y <= n; ++y)
        for (int x = 0; x <= n; ++x) {
            plane.positions.push_back({-half + x * step, -half + y * step, 0});
            plane.normals.push_back({0, 0, 1});
        }
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const std::uint32_t v = y * (n + 1) + x;
            plane.indices.insert(plane.indices.end(), {v, v + 1, v + n + 2, v, v + n + 2, v + n + 1});
        }
    s.shapes.push_back(plane);
    s.shapes.push_back(Sphere{Vec3(1, 0.5, 3), 2});
    s.lights.push_back(PointLight{Vec3(0, 0, 10), Rgb(1, 1, 1)});
    const RayScene rays(s);
    const TriangleVisibility vis(s, rays, 0.3);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u01(0, 1);
    int counts[3] = {0, 0, 0}, wrong = 0;
    for (std::size_t t = 0; t < plane.triangle_count(); ++t) {
        const TriangleVisibility::State state = vis.at(0, static_cast<int>(t), 0);
        ++counts[state];
        if (state == TriangleVisibility::kMixed) continue;
        const Vec3 &a = plane.positions[plane.indices[3 * t]], &b = plane.positions[plane.indices[3 * t + 1]],
                   &c = plane.positions[plane.indices[3 * t + 2]];
        for (int k = 0; k < 20; ++k) {
            double r1 = u01(rng), r2 = u01(rng);
            if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
            const Vec3 p = a + (b - a) * r1 + (c - a) * r2 + Vec3(0, 0, rays.epsilon());
            const Vec3 to_light = Vec3(0, 0, 10) - p;
            const bool blocked = rays.occluded(p, normalize(to_light), length(to_light));
            wrong += blocked != (state == TriangleVisibility::kShadowed);
        }
    }
    EXPECT_EQ(wrong, 0);
    // 2,935 lit, 185 shadowed, 80 mixed when written.
    EXPECT_GT(counts[TriangleVisibility::kLit], 2800);
    EXPECT_GT(counts[TriangleVisibility::kShadowed], 150);
    EXPECT_LT(counts[TriangleVisibility::kMixed], 150);
    EXPECT_GT(counts[TriangleVisibility::kMixed], 0);
    // A spacing below an eighth of the triangles' edges: every triangle is left to the shadow rays.
    const TriangleVisibility fine(s, rays, 0.05);
    for (std::size_t t = 0; t < plane.triangle_count(); ++t)
        ASSERT_EQ(fine.at(0, static_cast<int>(t), 0), TriangleVisibility::kMixed) << t;
    EXPECT_EQ(vis.at(1, 0, 0), TriangleVisibility::kMixed);  // the sphere: no triangles
}

}  // namespace matfit
