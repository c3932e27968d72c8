// The paper's translucent model (section 3.1.2): the material and its hooks (render/model.h);
// rendering in render/dipole.h (reference) and render/dipole_cache.h (fit path), the hooks in
// render/dipole_model.cpp.
#pragma once

#include <string>
#include <vector>

#include "matfit/render/model.h"

namespace matfit {

// Jensen et al. 2001 diffuse approximation, plus a highlight rendered with b. Coefficients per
// millimetre, RGB; eta and g shared by the channels.
struct DipoleMaterial {
    double eta = 1.3;                 // relative index of refraction, >= 1
    double g = 0;                     // Henyey-Greenstein mean cosine, in (-1, 1)
    Rgb sigma_s{1, 1, 1};             // scattering coefficient, 1/mm
    Rgb sigma_a{1, 1, 1};             // absorption coefficient, 1/mm
    double highlight_angle_deg = 10;  // b of the highlight, in (0, 90)
    bool multiple = true;             // dipole multiple scattering
    bool single = true;               // single scattering (Jensen 2001 section 4)
    bool specular = true;             // Fresnel-weighted Phong highlight
    // Entry transmission of the dipole: "fresnel" (Jensen 2001: E_i carries Ft(eta, cos theta_i))
    // or "diffuse" (pbrt-v2's convention: no angular Fresnel, the sum times 1 - F_dr(eta)).
    bool diffuse_entry = false;
};

// A translucent material's components from their names ("multiple", "single", "specular"), as the
// material file's "components" and fit's --components give them: "" on success, else what is wrong.
std::string set_dipole_components(DipoleMaterial& m, const std::vector<std::string>& names);

class DipoleCache;
struct DipoleCandidate;

template <>
struct ModelTraits<DipoleMaterial> {
    using M = DipoleMaterial;
    static constexpr const char* name = "dipole";
    static constexpr bool has_presets = true;  // Jensen et al. 2001's measured media (render/presets.h)
    static constexpr const char* default_optimizer = "ga+bobyqa";

    static M parse(JsonObject& o);
    static Json to_json(const M& m);

    static std::vector<ParameterInfo> parameters();
    static std::vector<double> to_vector(const M& m);
    static M from_vector(const M& prototype, std::span<const double> x);
    static std::vector<bool> unused(const M& prototype, std::span<const std::optional<double>> fixed);
    static std::string unused_reason(const M& prototype, const std::string& parameter);

    static std::unique_ptr<const ReferenceShader> reference(const Scene& scene, const RayScene& rays, const M& m,
                                                            const RenderOptions& options);

    using Cache = DipoleCache;
    using Prepared = std::shared_ptr<const DipoleCandidate>;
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
