#include <gtest/gtest.h>

#include <cmath>

#include "matfit/core/rng.h"
#include "matfit/render/lighting.h"
#include "matfit/render/renderer.h"

namespace matfit {

// Unit sphere at the origin seen by an orthographic camera looking down -z; pixel (x, y) of a
// W x W image with view_height 2.5 covers image-plane point (u, v).
static Scene sphere_scene(int w) {
    Scene s;
    s.camera.type = Camera::Type::orthographic;
    s.camera.eye = {0, 0, 5};
    s.camera.look_at = {0, 0, 0};
    s.camera.view_height = 2.5;
    s.camera.width = s.camera.height = w;
    s.shapes.push_back(Sphere{{0, 0, 0}, 1.0});
    return s;
}

static void plane_point(int w, int x, int y, double& u, double& v) {
    u = ((x + 0.5) / w * 2 - 1) * 1.25;
    v = (1 - (y + 0.5) / w * 2) * 1.25;
}

TEST(PhongExponent, HalfIntensityAtTheHighlightAngle) {
    EXPECT_NEAR(phong_exponent(60), 1.0, 1e-12);  // cos 60 = 1/2
    for (double b : {1.0, 5.0, 15.0, 30.0, 45.0}) {
        const double alpha = phong_exponent(b);
        EXPECT_NEAR(std::pow(std::cos(radians(b)), alpha), 0.5, 1e-12) << b;
    }
    EXPECT_NEAR(phong_exponent(15), 19.99373, 1e-4);  // ln 2 / -ln(cos 15 deg) = 0.693147 / 0.0346682
}

TEST(Phong, AnalyticSphereUnderAHeadOnDirectionalLight) {
    // Light travels along -z (from the camera): L = V = +z. At the visible point with normal
    // n = (u, v, sqrt(1 - u^2 - v^2)): N.L = n_z, R.V = 2 n_z^2 - 1, so eq. 1 gives
    // I = E (kd n_z + ks max(0, 2 n_z^2 - 1)^alpha).
    const int w = 33;
    Scene s = sphere_scene(w);
    s.lights.push_back(DirectionalLight{{0, 0, -1}, Rgb(2.0, 1.0, 0.5)});
    const RayScene rays(s);
    const PhongMaterial m{.kd = {0.6, 0.4, 0.2}, .ks = 0.3, .highlight_angle_deg = 20};
    const double alpha = phong_exponent(20);
    const Image img = render(s, rays, m);
    int checked = 0;
    for (int y = 0; y < w; ++y)
        for (int x = 0; x < w; ++x) {
            double u, v;
            plane_point(w, x, y, u, v);
            const double r2 = u * u + v * v;
            if (r2 > 0.98) {
                if (r2 > 1.02) {
                    EXPECT_EQ(img.at(x, y).r, 0.0) << "background must be 0";
                }
                continue;
            }
            const double nz = std::sqrt(1 - r2);
            const double spec = 0.3 * std::pow(std::max(0.0, 2 * nz * nz - 1), alpha);
            const Rgb e = Rgb(2.0, 1.0, 0.5) * 1.0;
            EXPECT_NEAR(img.at(x, y).r, e.r * (0.6 * nz + spec), 2e-5 * e.r);
            EXPECT_NEAR(img.at(x, y).g, e.g * (0.4 * nz + spec), 2e-5 * e.g);
            EXPECT_NEAR(img.at(x, y).b, e.b * (0.2 * nz + spec), 2e-5 * e.b);
            ++checked;
        }
    EXPECT_GT(checked, 500);  // pi (33 / 2.5)^2 = 547 pixels on the disc
}

TEST(Phong, PointLightFallsOffWithDistanceSquared) {
    // Centre pixel hits (0, 0, 1) with n = +z. Light at (0, 0, 3): d = 2, L = V = +z, N.L = 1, R.V = 1.
    Scene s = sphere_scene(9);
    s.lights.push_back(PointLight{{0, 0, 3}, Rgb(8, 8, 8)});
    const RayScene rays(s);
    const PhongMaterial m{.kd = {0.5, 0.5, 0.5}, .ks = 0.25, .highlight_angle_deg = 10};
    const Image img = render(s, rays, m);
    EXPECT_NEAR(img.at(4, 4).r, 8.0 / 4.0 * (0.5 + 0.25), 1e-5);
}

TEST(Phong, NoHighlightWhereTheLightIsBehindTheSurface) {
    // Light from +x only: the sphere's left half (u < 0) faces away, gets neither diffuse nor specular.
    Scene s = sphere_scene(21);
    s.lights.push_back(DirectionalLight{{-1, 0, 0}, Rgb(1, 1, 1)});
    const RayScene rays(s);
    const Image img = render(s, rays, PhongMaterial{.kd = {0.5, 0.5, 0.5}, .ks = 1, .highlight_angle_deg = 60});
    EXPECT_EQ(img.at(3, 10).r, 0.0f);
    EXPECT_GT(img.at(17, 10).r, 0.0f);
}

TEST(Phong, AmbientUsesKaOrKd) {
    Scene s = sphere_scene(9);
    s.ambient = Rgb(0.2, 0.2, 0.2);
    s.lights.push_back(DirectionalLight{{0, 0, 1}, Rgb(1, 1, 1)});  // lights the back only
    const RayScene rays(s);
    PhongMaterial m{.kd = {0.5, 0.25, 1}, .ks = 0, .highlight_angle_deg = 10};
    EXPECT_NEAR(render(s, rays, m).at(4, 4).g, 0.2 * 0.25, 1e-7);
    m.ka = Rgb(1, 1, 1);
    EXPECT_NEAR(render(s, rays, m).at(4, 4).g, 0.2, 1e-7);
}

TEST(Shadows, AnOccluderBlocksTheLight) {
    // A small sphere between the light and the big one: the centre pixel of the big sphere
    // goes dark; a pixel off to the side stays lit.
    Scene s = sphere_scene(41);
    s.shapes.push_back(Sphere{{0, 0, 3}, 0.3});
    s.camera.eye = {0, -8, 0.2};  // look from the side so both spheres are visible
    s.camera.look_at = {0, 0, 0.2};
    s.camera.up = {0, 0, 1};
    s.camera.view_height = 5;
    s.lights.push_back(DirectionalLight{{0, 0, -1}, Rgb(1, 1, 1)});
    const RayScene rays(s);
    // Top of the big sphere (0, 0, 1) is directly under the occluder.
    const auto top = rays.intersect(Ray{{0, 0, 1.5}, {0, 0, -1}});
    ASSERT_TRUE(top.has_value());
    const Incidence inc{{0, 0, 1}, Rgb(1, 1, 1), 1e30};
    EXPECT_FALSE(visible(rays, *top, inc));
    const auto side = rays.intersect(Ray{{0.8, 0, 1.5}, {0, 0, -1}});
    ASSERT_TRUE(side.has_value());
    EXPECT_TRUE(visible(rays, *side, inc));
    // And the shaded value at the top is zero (no ambient).
    const PhongMaterial m{.kd = {1, 1, 1}, .ks = 0.5, .highlight_angle_deg = 10};
    EXPECT_EQ(shade_phong(s, rays, *top, {0, -1, 0}, m).r, 0.0);
    EXPECT_GT(shade_phong(s, rays, *side, {0, -1, 0}, m).r, 0.0);
}

TEST(Shadows, PointLightBeyondAnObjectIsNotBlockedByThingsBehindIt) {
    // A sphere behind the light must not shadow: the shadow ray stops at the light.
    Scene s = sphere_scene(9);
    s.shapes.push_back(Sphere{{0, 0, 6}, 0.5});
    s.lights.push_back(PointLight{{0, 0, 3}, Rgb(4, 4, 4)});
    const RayScene rays(s);
    const auto hit = rays.intersect(Ray{{0, 0, 2}, {0, 0, -1}});
    ASSERT_TRUE(hit.has_value());
    EXPECT_TRUE(visible(rays, *hit, incidence(s.lights[0], hit->position)));
}

TEST(ShadingCache, MatchesTheReferenceRendererAtRandomMaterials) {
    Scene s = sphere_scene(48);
    s.shapes.push_back(Sphere{{0.9, 0.6, 0.9}, 0.3});  // casts a shadow
    s.lights.push_back(PointLight{{3, 3, 4}, Rgb(20, 18, 15)});
    s.lights.push_back(DirectionalLight{{1, 0.2, -1}, Rgb(0.3, 0.4, 0.5)});
    s.ambient = Rgb(0.05, 0.05, 0.05);
    s.exposure = 0.7;
    const RayScene rays(s);
    for (int spp : {1, 4}) {
        const auto px = visible_pixels(s, rays);
        ASSERT_GT(px.size(), 500u);
        const ShadingCache cache(s, rays, px, PhongMaterial{}, RenderOptions{.samples_per_pixel = spp});
        Rng rng(7, spp);
        for (int trial = 0; trial < 10; ++trial) {
            const PhongMaterial m{.kd = {rng.uniform(), rng.uniform(), rng.uniform()},
                                  .ks = rng.uniform(),
                                  .highlight_angle_deg = rng.uniform(0.5, 60)};
            const Image ref = render(s, rays, m, RenderOptions{.samples_per_pixel = spp});
            const Image fast = cache.image(m);
            for (std::uint32_t p : px)
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(fast.at(p)[c], ref.at(p)[c], 1e-5 * std::max(1e-3, ref.at(p)[c])) << p;
        }
    }
}

}  // namespace matfit
