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
}

}  // namespace matfit
