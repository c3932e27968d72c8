// Measured materials of Jensen, Marschner, Levoy, Hanrahan 2001 (their Figure 5 table), as
// reduced scattering sigma_s' and absorption sigma_a per mm, RGB. Transcribed from the table in
// pbrt-v3 src/core/medium.cpp (github mmp/pbrt-v3 @ 2f208c19, BSD-2-Clause), which reproduces it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "matfit/core/color.h"

namespace matfit {

struct MeasuredMaterial {
    const char* name;
    Rgb sigma_s_prime;  // 1/mm
    Rgb sigma_a;        // 1/mm
};

const std::vector<MeasuredMaterial>& jensen2001_presets();
std::optional<MeasuredMaterial> find_preset(const std::string& name);  // case-insensitive

// What a preset does not give: Jensen et al. rendered their measured materials with eta = 1.3;
// g = 0 makes sigma_s = sigma_s'; the highlight angle is our choice.
constexpr double kPresetEta = 1.3;
constexpr double kPresetG = 0.0;
constexpr double kPresetHighlightDeg = 20.0;

}  // namespace matfit
