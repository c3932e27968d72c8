#include <gtest/gtest.h>

#include "matfit/core/error.h"
#include "matfit/render/material_io.h"
#include "test_util.h"

namespace matfit {

TEST(MaterialIo, InlineAndFileRoundTrip) {
    const Material m = load_material(R"({"model": "phong", "kd": [0.7, 0.4, 0.2], "ks": 0.3, "b_deg": 15})");
    const auto& p = std::get<PhongMaterial>(m);
    EXPECT_EQ(p.kd.g, 0.4);
    EXPECT_EQ(p.ks, 0.3);
    EXPECT_EQ(p.highlight_angle_deg, 15);
    EXPECT_FALSE(p.ka.has_value());
    const auto dir = testing::temp_dir();
    write_material((dir / "m.json").string(), m);
    const Material back = load_material((dir / "m.json").string());  // (a reference into the temporary dangled: ASan)
    const auto& q = std::get<PhongMaterial>(back);
    EXPECT_EQ(q.kd.r, p.kd.r);
    EXPECT_EQ(q.highlight_angle_deg, p.highlight_angle_deg);
}

TEST(MaterialIo, ErrorsNameTheField) {
    auto msg = testing::message_of<InputError>(
        [] { load_material(R"({"model": "phong", "kd": [0.7, 0.4, 0.2], "ks": 0.3, "b_deg": 95})"); });
    EXPECT_EQ(msg, "--material: b_deg: expected a highlight angle in (0, 90) degrees");
    msg = testing::message_of<InputError>(
        [] { load_material(R"({"model": "phong", "kD": [0.7, 0.4, 0.2], "ks": 0.3, "b_deg": 5})"); });
    EXPECT_EQ(msg, "--material: kd: missing required field (found 'kD': did you mean 'kd'?)");
    msg = testing::message_of<InputError>(
        [] { load_material(R"({"model": "phong", "kd": [0.7, 0.4, 0.2], "kD": 1, "ks": 0.3, "b_deg": 5})"); });
    EXPECT_EQ(msg, "--material: unknown field 'kD'; did you mean 'kd'?");
    msg = testing::message_of<InputError>([] { load_material(R"({"model": "ward"})"); });
    EXPECT_NE(msg.find("unknown model 'ward'"), std::string::npos);
    msg = testing::message_of<InputError>([] { load_material("/nonexistent/m.json"); });
    EXPECT_EQ(msg, "/nonexistent/m.json: file not found");
    // A name longer than the system allows is a missing file, not an exception from the file
    // system (found by fuzz_material: fuzz/regressions/material/name-too-long, replayed there
    // no longer since that target fuzzes inline JSON only).
    const std::string long_name(5000, 'm');
    msg = testing::message_of<InputError>([&] { load_material(long_name); });
    EXPECT_NE(msg.find(": file not found"), std::string::npos) << msg.substr(0, 100);
}

// The plastic model's file: every field, ks 1 by default, the range checks named by field.
TEST(MaterialIo, PlasticFieldsAndTheirRanges) {
    const Material m = load_material(R"({"model": "plastic", "kd": [0.5, 0.4, 0.3], "alpha": 0.1, "eta": 1.5})");
    const auto& p = std::get<PlasticMaterial>(m);
    EXPECT_EQ(p.kd.b, 0.3);
    EXPECT_EQ(p.alpha, 0.1);
    EXPECT_EQ(p.eta, 1.5);
    EXPECT_EQ(p.ks, 1.0);
    EXPECT_FALSE(p.nonlinear);
    const auto dir = testing::temp_dir();
    PlasticMaterial q = p;
    q.nonlinear = true;
    q.ks = 0.25;
    write_material((dir / "p.json").string(), q);
    const auto back = std::get<PlasticMaterial>(load_material((dir / "p.json").string()));
    EXPECT_TRUE(back.nonlinear);
    EXPECT_EQ(back.ks, 0.25);
    auto error_of = [](const std::string& json) {
        return testing::message_of<InputError>([&] { load_material(json); });
    };
    EXPECT_EQ(error_of(R"({"model": "plastic", "kd": [0.5, 1.2, 0.3], "alpha": 0.1, "eta": 1.5})"),
              "--material: kd: expected values in [0, 1]");
    EXPECT_EQ(error_of(R"({"model": "plastic", "kd": [0.5, 0.4, 0.3], "alpha": 0, "eta": 1.5})"),
              "--material: alpha: expected a GGX roughness in (0, 1]");
    EXPECT_EQ(error_of(R"({"model": "plastic", "kd": [0.5, 0.4, 0.3], "alpha": 1.5, "eta": 1.5})"),
              "--material: alpha: expected a GGX roughness in (0, 1]");
    EXPECT_EQ(error_of(R"({"model": "plastic", "kd": [0.5, 0.4, 0.3], "alpha": 0.1, "eta": 0.9})"),
              "--material: eta: expected a relative index of refraction in [1, 3]");
    EXPECT_EQ(error_of(R"({"model": "plastic", "kd": [0.5, 0.4, 0.3], "alpha": 0.1})"),
              "--material: eta: missing required field");
}

}  // namespace matfit
