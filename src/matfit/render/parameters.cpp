#include "matfit/render/parameters.h"

#include <cmath>
#include <sstream>

namespace matfit {

bool ValueRange::contains(double v) const {
    if (std::isnan(v)) return false;
    const bool above = lower_open || std::isinf(lower) ? v > lower : v >= lower;
    const bool below = upper_open || std::isinf(upper) ? v < upper : v <= upper;
    return above && below;
}

std::string ValueRange::describe() const { return what + bounds(); }

std::string ValueRange::bounds() const {
    std::ostringstream os;
    if (std::isinf(upper)) {
        os << (lower_open ? " > " : " >= ") << lower;
    } else if (std::isinf(lower)) {
        os << (upper_open ? " < " : " <= ") << upper;
    } else {
        os << " in " << (lower_open ? "(" : "[") << lower << ", " << upper << (upper_open ? ")" : "]");
    }
    os << unit;
    return os.str();
}

}  // namespace matfit

namespace matfit {

double checked_number(JsonObject& o, const std::string& key, const ValueRange& valid, std::optional<double> fallback) {
    if (!fallback && !o.has(key)) o.fail(key, "missing required field");
    const double v = fallback ? o.number(key, *fallback) : o.number(key);
    if (!valid.contains(v)) o.fail(key, "expected " + valid.describe());
    return v;
}

Rgb checked_rgb(JsonObject& o, const std::string& key, const ValueRange& valid) {
    const auto a = o.vec3(key);
    for (double v : a)
        if (!valid.contains(v)) o.fail(key, "expected values" + valid.bounds());
    return {a[0], a[1], a[2]};
}

}  // namespace matfit
