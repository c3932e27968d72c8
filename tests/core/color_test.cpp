#include <cstdio>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "matfit/core/color.h"

namespace matfit {

TEST(Srgb, KnownValuesFromTheStandard) {
    EXPECT_DOUBLE_EQ(srgb_encode(0.0), 0.0);
    EXPECT_NEAR(srgb_encode(1.0), 1.0, 1e-12);
    EXPECT_NEAR(srgb_encode(0.0031308), 12.92 * 0.0031308, 1e-12);  // the linear segment's end
    EXPECT_NEAR(srgb_encode(0.5), 0.735356983, 1e-8);               // 1.055 * 0.5^(1/2.4) - 0.055
    EXPECT_NEAR(srgb_decode(0.5), 0.214041140, 1e-8);
    EXPECT_EQ(srgb_encode(-1.0), 0.0);
}

TEST(Srgb, RoundTripOverTheWholeRangeAndAboveOne) {
    for (double v = 0; v <= 4.0; v += 0.001) EXPECT_NEAR(srgb_decode(srgb_encode(v)), v, 1e-12 * (1 + v)) << v;
}

TEST(Srgb, ExtendedCurveIsMonotoneAboveOne) {
    double prev = srgb_encode(1.0);
    for (double v = 1.01; v < 10; v += 0.01) {
        const double e = srgb_encode(v);
        EXPECT_GT(e, prev);
        prev = e;
    }
}

TEST(Srgb, FastVersionStaysWithinItsStatedError) {
    // Dense sampling of [0, 1], the knee at 0.0031308 included; absolute error there, relative above.
    double worst = 0, worst_relative = 0;
    for (int i = 0; i <= 2'000'000; ++i) {
        const double v = i / 2'000'000.0;
        worst = std::max(worst, std::abs(srgb_encode_fast(v) - srgb_encode(v)));
    }
    for (double v = 1; v < 1e6; v *= 1.0001)
        worst_relative = std::max(worst_relative, std::abs(srgb_encode_fast(v) / srgb_encode(v) - 1));
    EXPECT_EQ(srgb_encode_fast(2.5), srgb_encode(2.5));  // the exact curve above 1
    std::printf("fast sRGB: absolute error on [0, 1] %.2e (above 1: %.2e)\n", worst, worst_relative);
    EXPECT_LT(worst, 1e-6);
    EXPECT_LT(worst_relative, 1e-6);
    EXPECT_GT(worst, 0.0);  // it is an approximation
    EXPECT_EQ(srgb_encode_fast(-0.5), 0.0);
    EXPECT_EQ(srgb_encode_fast(std::nan("")), 0.0);
    EXPECT_EQ(srgb_encode_fast(0.0), 0.0);
    EXPECT_NEAR(srgb_encode_fast(0.002), 12.92 * 0.002, 3e-9);  // the linear segment, to float precision
}

TEST(YCbCr, Bt601Matrix) {
    // White and black are achromatic.
    auto w = to_ycbcr({1, 1, 1});
    EXPECT_NEAR(w.y, 1, 1e-12);
    EXPECT_NEAR(w.cb, 0, 1e-12);
    EXPECT_NEAR(w.cr, 0, 1e-12);
    // The rows of the BT.601 matrix (Poynton): Y = .299 R + .587 G + .114 B,
    // Cb = -.168736 R - .331264 G + .5 B, Cr = .5 R - .418688 G - .081312 B.
    auto r = to_ycbcr({1, 0, 0}), g = to_ycbcr({0, 1, 0}), b = to_ycbcr({0, 0, 1});
    EXPECT_NEAR(r.y, 0.299, 1e-12);
    EXPECT_NEAR(g.y, 0.587, 1e-12);
    EXPECT_NEAR(b.y, 0.114, 1e-12);
    EXPECT_NEAR(r.cb, -0.168736, 1e-6);
    EXPECT_NEAR(g.cb, -0.331264, 1e-6);
    EXPECT_NEAR(b.cb, 0.5, 1e-12);
    EXPECT_NEAR(r.cr, 0.5, 1e-12);
    EXPECT_NEAR(g.cr, -0.418688, 1e-6);
    EXPECT_NEAR(b.cr, -0.081312, 1e-6);
}

TEST(YCbCr, SquaredDistance) {
    EXPECT_DOUBLE_EQ(squared_distance({1, 2, 3}, {1, 2, 3}), 0);
    EXPECT_DOUBLE_EQ(squared_distance({1, 0, 0}, {0, 1, 1}), 3);
}

}  // namespace matfit
