#include <gtest/gtest.h>

#include <cmath>

#include "matfit/scene/camera.h"

namespace matfit {

static Camera looking_down_minus_z(int w, int h) {
    Camera c;
    c.eye = {0, 0, 5};
    c.look_at = {0, 0, 0};
    c.up = {0, 1, 0};
    c.fov_y_deg = 90;
    c.width = w;
    c.height = h;
    return c;
}

TEST(Camera, FrameIsRightHandedWithRightEqualForwardCrossUp) {
    const CameraFrame f = camera_frame(looking_down_minus_z(4, 4));
    EXPECT_NEAR(f.forward.z, -1, 1e-12);
    EXPECT_NEAR(f.right.x, 1, 1e-12);  // (-z) x y = +x
    EXPECT_NEAR(f.up.y, 1, 1e-12);
}

TEST(Camera, RaysGoThroughPixelCentresRowZeroAtTheTop) {
    const Camera c = looking_down_minus_z(4, 2);  // aspect 2
    const CameraFrame f = camera_frame(c);
    // fov 90: the image plane at distance 1 spans y in [-1, 1] and x in [-2, 2] (aspect 2).
    // Pixel (0, 0)'s centre is at (-2 + 0.5, 1 - 0.5) = (-1.5, 0.5).
    const Ray r = camera_ray(c, f, 0.5, 0.5);
    const Vec3 expect = normalize(Vec3(-1.5, 0.5, -1));
    EXPECT_NEAR(r.direction.x, expect.x, 1e-12);
    EXPECT_NEAR(r.direction.y, expect.y, 1e-12);
    EXPECT_NEAR(r.direction.z, expect.z, 1e-12);
    // Bottom-right pixel (3, 1) centre: (1.5, -0.5).
    const Ray q = camera_ray(c, f, 3.5, 1.5);
    const Vec3 e2 = normalize(Vec3(1.5, -0.5, -1));
    EXPECT_NEAR(q.direction.x, e2.x, 1e-12);
    EXPECT_NEAR(q.direction.y, e2.y, 1e-12);
    EXPECT_EQ(r.origin.z, 5);
}

TEST(Camera, VerticalFieldOfViewIsTheFullAngle) {
    Camera c = looking_down_minus_z(100, 100);
    c.fov_y_deg = 40;
    const CameraFrame f = camera_frame(c);
    // The top edge of the image (py = 0) is 20 degrees above the axis.
    const Ray top = camera_ray(c, f, 50, 0);
    EXPECT_NEAR(std::atan2(top.direction.y, -top.direction.z), radians(20), 1e-12);
}

TEST(Camera, OrthographicRaysAreParallelAndSpanViewHeight) {
    Camera c = looking_down_minus_z(20, 10);
    c.type = Camera::Type::orthographic;
    c.view_height = 2;
    const CameraFrame f = camera_frame(c);
    const Ray a = camera_ray(c, f, 0, 0), b = camera_ray(c, f, 20, 10);
    EXPECT_NEAR(a.direction.z, -1, 1e-12);
    EXPECT_NEAR(b.direction.z, -1, 1e-12);
    EXPECT_NEAR(a.origin.y, 1, 1e-12);  // top edge at +view_height / 2
    EXPECT_NEAR(b.origin.y, -1, 1e-12);
    EXPECT_NEAR(a.origin.x, -2, 1e-12);  // width = view_height * aspect
    EXPECT_NEAR(b.origin.x, 2, 1e-12);
}

}  // namespace matfit
