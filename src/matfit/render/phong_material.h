// The Phong model (paper section 3.1.1, eq. 1, 2): the material and its hooks (render/model.h);
// shading in render/phong.h, the hooks in render/phong_model.cpp.
#pragma once

#include <cmath>
#include <optional>

#include "matfit/core/vec.h"
#include "matfit/render/model.h"

namespace matfit {

// kd per channel, ks and the highlight angle b shared by the three channels. ka is used only when
// the scene has ambient light; absent, it equals kd.
struct PhongMaterial {
    Rgb kd{0.5, 0.5, 0.5};
    double ks = 0.5;
    double highlight_angle_deg = 10;  // the paper's b, in degrees, in (0, 90)
    std::optional<Rgb> ka;

    Rgb ambient_reflectance() const { return ka ? *ka : kd; }
};

// Phong exponent from the highlight angle b (paper eq. 2): alpha = -ln 2 / ln(cos b),
// i.e. (R.V)^alpha falls to one half at an angle b from the mirror direction.
inline double phong_exponent(double highlight_angle_deg) {
    return -std::log(2.0) / std::log(std::cos(radians(highlight_angle_deg)));
}

struct PhongTerms;

template <>
struct ModelTraits<PhongMaterial> {
    using M = PhongMaterial;
    static constexpr const char* name = "phong";
    static constexpr bool has_presets = false;
    static constexpr const char* default_optimizer = "varpro+bobyqa";

    static M parse(JsonObject& o);
    static Json to_json(const M& m);

    static std::vector<ParameterInfo> parameters();
    static std::vector<double> to_vector(const M& m);
    static M from_vector(const M& prototype, std::span<const double> x);
    static std::vector<bool> unused(const M& prototype, std::span<const std::optional<double>> fixed);
    static std::string unused_reason(const M& prototype, const std::string& parameter);

    static std::unique_ptr<const ReferenceShader> reference(const Scene& scene, const RayScene& rays, const M& m,
                                                            const RenderOptions& options);

    using Cache = PhongTerms;
    using Prepared = double;  // the exponent alpha
    static std::shared_ptr<const Cache> build_cache(const Scene& scene, const RayScene& rays,
                                                    std::span<const std::uint32_t> pixels,
                                                    const RenderOptions& options);
    static std::size_t cache_bytes(const Cache& c);
    static Prepared prepare(const Cache& c, const M& m);
    static void shade_block(const Cache& c, const Scene& scene, std::span<const M* const> ms,
                            std::span<const Prepared> prepared, std::span<const Rgb> ambient, std::size_t begin,
                            std::size_t count,
                            std::span<Rgb> out);

    static void fit_cache_options(RenderOptions& options, const ParameterRanges& range);
    static std::optional<double> refined_spacing_mm(const M& found, const RenderOptions& options);
    static void warn_about(const Scene& scene);
};

}  // namespace matfit
