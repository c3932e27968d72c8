// What a reflectance model publishes about each of its parameters (cf. Mitsuba 3's traverse()):
// the name used in material files and --fix, the values it may take at all (checked once, for
// material files and --fix alike), and the box a fit searches with the paper's starting value.
#pragma once

#include <limits>
#include <optional>
#include <string>

#include "matfit/core/color.h"
#include "matfit/core/json_reader.h"

namespace matfit {

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The values a parameter may take: an interval, each end open or closed (an infinite end is open).
struct ValueRange {
    double lower = -std::numeric_limits<double>::infinity();
    double upper = std::numeric_limits<double>::infinity();
    bool lower_open = false, upper_open = false;
    const char* what = "a value";  // "a highlight angle"
    const char* unit = "";         // " degrees", " (per mm)"

    bool contains(double v) const;  // false for NaN
    // "a highlight angle in (0, 90) degrees", "a value >= 0".
    std::string describe() const;
    std::string bounds() const;  // " in (0, 90) degrees", " >= 0"
};

struct ParameterInfo {
    std::string name;      // as in material files and --fix: kd_r, ks, b_deg, ...
    double lower, upper;   // search bounds, physical units
    double paper_initial;  // the paper's Table 2
    std::string unit;      // for reports
    bool log = false;      // searched as ln(value): coefficients that span decades
    ValueRange valid{};    // every value the model accepts (a fixed value may lie outside the box)
};

// A material file's number field, or its fallback when absent and `fallback` is given; fails
// naming the field unless the value lies in `valid` ("expected a highlight angle in (0, 90) degrees").
double checked_number(JsonObject& o, const std::string& key, const ValueRange& valid,
                      std::optional<double> fallback = std::nullopt);
// The same for an RGB triple, every channel in `valid` ("expected values > 0 (per mm)").
Rgb checked_rgb(JsonObject& o, const std::string& key, const ValueRange& valid);

}  // namespace matfit
