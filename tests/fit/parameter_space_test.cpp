#include <gtest/gtest.h>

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
    s.fix("ks=0");
    s.fix("kd", 0.25);  // all three channels
    EXPECT_EQ(s.free_indices(), (std::vector<std::size_t>{4}));
    EXPECT_EQ(s.free_bounds().dimension(), 1u);
    EXPECT_EQ(s.expand(std::vector<double>{12}), (std::vector<double>{0.25, 0.25, 0.25, 0, 12}));
}

TEST(ParameterSpace, BadFixesAreInputErrors) {
    ParameterSpace s = ParameterSpace::phong();
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("kz=1"); }),
              "--fix: unknown parameter 'kz' for model phong; did you mean 'ks'?");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("ks"); }), "--fix: 'ks': expected NAME=VALUE, e.g. ks=0");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("ks=abc"); }), "--fix: 'ks=abc': 'abc' is not a number");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("b_deg=90"); }),
              "--fix: b_deg=90: expected a highlight angle in (0, 90) degrees");
    EXPECT_EQ(testing::message_of<InputError>([&] { s.fix("ks=-1"); }), "--fix: ks=-1: expected a value >= 0");
}

}  // namespace matfit
