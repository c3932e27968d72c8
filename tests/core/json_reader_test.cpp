#include <gtest/gtest.h>

#include "matfit/core/error.h"
#include "matfit/core/json_reader.h"
#include "test_util.h"

namespace matfit {

TEST(JsonReader, SyntaxErrorsGiveLineAndColumn) {
    const auto msg =
        testing::message_of<InputError>([] { parse_json_text("{\n  \"a\": 1,\n  \"b\": ]\n}", "s.json"); });
    EXPECT_NE(msg.find("s.json: invalid JSON at line 3, column 8"), std::string::npos) << msg;
}

// Found by fuzz_scene (fuzz/regressions/scene/number-overflow): nlohmann reports a number too large
// for a double as out_of_range, not as a parse error; it escaped as an internal error.
TEST(JsonReader, ANumberTooLargeIsAnInputError) {
    const std::string msg = testing::message_of<InputError>([] { parse_json_text("{\"a\": 1e400}", "n.json"); });
    EXPECT_NE(msg.find("n.json: invalid JSON: number overflow parsing '1e400'"), std::string::npos) << msg;
}

TEST(JsonReader, UnknownFieldsAreRejectedWithASuggestion) {
    const Json j = Json::parse(R"({"sigmaA": 1, "eta": 1.3})");
    JsonObject o(j, "m.json", "");
    o.number("eta");
    const auto msg = testing::message_of<InputError>([&] { o.finish({"eta", "sigma_a", "sigma_s"}); });
    EXPECT_EQ(msg, "m.json: unknown field 'sigmaA'; did you mean 'sigma_a'?");
}

TEST(JsonReader, TypeErrorsNameTheFieldPath) {
    const Json j = Json::parse(R"({"camera": {"width": "wide", "eye": [1, 2]}})");
    JsonObject root(j, "s.json", "");
    JsonObject cam = root.object("camera");
    auto msg = testing::message_of<InputError>([&] { cam.integer("width"); });
    EXPECT_EQ(msg, "s.json: camera.width: expected an integer, found string");
    msg = testing::message_of<InputError>([&] { cam.vec3("eye"); });
    EXPECT_EQ(msg, "s.json: camera.eye: expected an array of 3 numbers, found [1,2]");
    msg = testing::message_of<InputError>([&] { cam.number("fov_y_deg"); });
    EXPECT_EQ(msg, "s.json: camera.fov_y_deg: missing required field");
}

TEST(JsonReader, ClosestMatch) {
    EXPECT_EQ(closest_match("fov_deg", {"fov_y_deg", "width"}), "fov_y_deg");
    EXPECT_EQ(closest_match("zzzzzz", {"fov_y_deg", "width"}), "");
}

}  // namespace matfit
