#include <gtest/gtest.h>

#include <cmath>

#include "matfit/core/error.h"
#include "matfit/fit/parameter_space.h"
#include "test_util.h"

namespace matfit {

TEST(ParameterSpace, PhongHasThePapersFiveParametersAndTable2Start) {
    const ParameterSpace s = ParameterSpace::phong();
    ASSERT_EQ(s.size(), 5u);
    EXPECT_EQ(s.free_paper_initial(), (std::vector<double>{0.5, 0.5, 0.5, 0.5, 10}));
    const auto m = std::get<PhongMaterial>(s.to_material(std::vector<double>{0.1, 0.2, 0.3, 0.4, 20}));
    EXPECT_EQ(m.kd.b, 0.3);
    EXPECT_EQ(m.ks, 0.4);
    EXPECT_EQ(m.highlight_angle_deg, 20);
    EXPECT_EQ(s.from_material(m), (std::vector<double>{0.1, 0.2, 0.3, 0.4, 20}));
}

TEST(ParameterSpace, FixRemovesGenesAndExpandRestoresThem) {
    ParameterSpace s = ParameterSpace::phong();
    s.fix("ks=0.3");
    s.fix("kd", 0.25);  // all three channels
    EXPECT_EQ(s.free_indices(), (std::vector<std::size_t>{4}));
    EXPECT_EQ(s.free_bounds().dimension(), 1u);
    EXPECT_EQ(s.expand(std::vector<double>{12}), (std::vector<double>{0.25, 0.25, 0.25, 0.3, 12}));
}

// ks = 0 is Lambertian: b no longer changes the image, so it is unused (not searched, reported so).
TEST(ParameterSpace, KsZeroLeavesTheHighlightAngleUnused) {
    ParameterSpace s = ParameterSpace::phong();
    s.fix("ks=0");
    EXPECT_EQ(s.free_indices(), (std::vector<std::size_t>{0, 1, 2}));
    EXPECT_TRUE(s.is_unused(4));
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("b_deg=5"); }),
              "--fix: b_deg is not used when ks = 0 (a Lambertian fit)");
    ParameterSpace t = ParameterSpace::phong();  // b fixed first stays as fixed
    t.fix("b_deg=5");
    t.fix("ks=0");
    EXPECT_FALSE(t.is_unused(4));
    EXPECT_EQ(t.expand(std::vector<double>{0.1, 0.2, 0.3}), (std::vector<double>{0.1, 0.2, 0.3, 0, 5}));
}

TEST(ParameterSpace, BadFixesAreInputErrors) {
    ParameterSpace s = ParameterSpace::phong();
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("kz=1"); }),
              "--fix: unknown parameter 'kz' for model phong; did you mean 'ks'?");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("ks"); }), "--fix: 'ks': expected NAME=VALUE, e.g. ks=0");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("ks=abc"); }), "--fix: 'ks=abc': 'abc' is not a number");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("b_deg=90"); }),
              "--fix: b_deg=90: expected a highlight angle in (0, 90) degrees");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("ks=-1"); }),
              "--fix: ks=-1: expected a specular weight >= 0");
}

TEST(ParameterSpace, DipoleHasNineParametersTable2StartAndLogCoefficients) {
    const ParameterSpace s = ParameterSpace::dipole();
    ASSERT_EQ(s.size(), 9u);
    const optim::BoxBounds b = s.free_bounds();
    ASSERT_EQ(b.dimension(), 9u);
    // Coefficients are searched as ln(value): the box is [ln lo, ln hi] and the GA sees them as log genes.
    EXPECT_DOUBLE_EQ(b.lower[2], std::log(0.01));
    EXPECT_DOUBLE_EQ(b.upper[5], std::log(10.0));
    EXPECT_TRUE(b.is_log(2) && b.is_log(7) && !b.is_log(0) && !b.is_log(8));
    // Table 2: eta 1.3, g 0, sigma 1 (ln 1 = 0), b 10 deg; expand returns physical values.
    const auto init = s.expand(s.free_paper_initial());
    EXPECT_EQ(init, (std::vector<double>{1.3, 0, 1, 1, 1, 1, 1, 1, 10}));
    std::vector<double> genes(9, 0.0);
    genes[5] = std::log(0.0021);
    genes[0] = 1.5;
    const auto m = std::get<DipoleMaterial>(s.to_material(s.expand(genes)));
    EXPECT_NEAR(m.sigma_a.r, 0.0021, 1e-15);
    EXPECT_EQ(m.eta, 1.5);
    EXPECT_EQ(s.from_material(m), s.expand(genes));
}

TEST(ParameterSpace, DipoleComponentsLeaveUnusedParametersOut) {
    DipoleMaterial only_medium;
    only_medium.specular = false;
    const ParameterSpace a = ParameterSpace::dipole(only_medium);
    EXPECT_TRUE(a.is_unused(8));  // b_deg shapes only the highlight
    EXPECT_EQ(a.free_indices().size(), 8u);
    DipoleMaterial only_highlight;
    only_highlight.multiple = only_highlight.single = false;
    ParameterSpace h = ParameterSpace::dipole(only_highlight);
    EXPECT_EQ(h.free_indices(), (std::vector<std::size_t>{0, 8}));  // eta (Fresnel) and b
    EXPECT_EQ(testing::message_of<InputError>([&] { h.fix("g=0.2"); }),
              "--fix: g is not used by the chosen components (add 'multiple' or 'single')");
    // The built material carries the components.
    const auto m = std::get<DipoleMaterial>(h.to_material(h.expand(std::vector<double>{1.4, 15})));
    EXPECT_FALSE(m.multiple || m.single);
    EXPECT_TRUE(m.specular);
}

TEST(ParameterSpace, DipoleFixesAreCheckedPerParameter) {
    ParameterSpace s = ParameterSpace::dipole();
    s.fix("sigma_a=0.01");  // the three channels
    s.fix("g=0");
    EXPECT_EQ(s.free_indices(), (std::vector<std::size_t>{0, 2, 3, 4, 8}));
    EXPECT_EQ(s.range("eta"), std::make_pair(1.0, 2.0));
    s.fix("eta=1.45");
    EXPECT_EQ(s.range("eta"), std::make_pair(1.45, 1.45));
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("eta=0.9"); }),
              "--fix: eta=0.9: expected a relative index of refraction in [1, 3]");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("g=1"); }), "--fix: g=1: expected a mean cosine in (-1, 1)");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("sigma_s_r=0"); }),
              "--fix: sigma_s_r=0: expected a scattering coefficient > 0 (per mm)");
    EXPECT_EQ(
        testing::message_of<InputError>([&] { s.fix("sigma_x=1"); }).rfind("--fix: unknown parameter 'sigma_x'", 0),
        0u);
}

}  // namespace matfit
