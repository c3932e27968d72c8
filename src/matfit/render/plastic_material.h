// The layered plastic model (issue 16): a rough dielectric coating (GGX microfacets, Walter et al.
// 2007) over a diffuse base, evaluated as Mitsuba 3's `roughplastic` does; the material and its
// hooks (render/model.h). Shading in render/plastic.h, the hooks in render/plastic_model.cpp.
#pragma once

#include "matfit/render/model.h"

namespace matfit {

// kd: the diffuse base's RGB reflectance; alpha: the coating's GGX roughness (isotropic); eta: its
// index relative to the outside; ks: a scalar weight of the coating's reflection (1 = physical,
// Mitsuba 3's specular_reflectance). `nonlinear` is Mitsuba's option of the same name (a setting,
// not a parameter): the base's light reflected back by the coating is tinted by kd again.
struct PlasticMaterial {
    Rgb kd{0.5, 0.5, 0.5};
    double alpha = 0.1;
    double eta = 1.5;
    double ks = 1;
    bool nonlinear = false;
};

class PlasticTerms;
struct PlasticCoating;

template <>
struct ModelTraits<PlasticMaterial> {
    using M = PlasticMaterial;
    static constexpr const char* name = "plastic";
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

    using Cache = PlasticTerms;
    using Prepared = std::shared_ptr<const PlasticCoating>;
    static std::shared_ptr<const Cache> build_cache(const Scene& scene, const RayScene& rays,
                                                    std::span<const std::uint32_t> pixels,
                                                    const RenderOptions& options);
    static std::size_t cache_bytes(const Cache& c);
    static Prepared prepare(const Cache& c, const M& m);
    static void shade_block(const Cache& c, const Scene& scene, std::span<const M* const> ms,
                            std::span<const Prepared> prepared, std::span<const Rgb> ambient, std::size_t begin,
                            std::size_t count, std::span<Rgb> out);

    static void fit_cache_options(RenderOptions& options, const ParameterRanges& range);
    static std::optional<double> refined_spacing_mm(const M& found, const RenderOptions& options);
    static void warn_about(const Scene& scene);
};

}  // namespace matfit
