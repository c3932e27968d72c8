// The seam every reflectance model plugs into (issue 15; docs/architecture.md, "Adding a model").
//
// A model is a material struct plus a specialisation of ModelTraits<M>, declared in the model's
// own header (render/<model>_material.h) and defined in its own source (render/<model>_model.cpp),
// and one entry in the list of models (`Material`, render/material.h). The primary template has no
// definition: generic code (material files, the reference renderer, the fit's cache, the
// parameter space, the search plan) reaches every model through ModelTraits, so a model whose
// traits are missing, or miss a hook, does not compile, and every dispatch is a visit of the
// variant with no default arm. What each model must provide:
//
//   static constexpr const char* name;               // "phong": material files, --model
//   static constexpr bool has_presets;                // material files' "preset" names one of its presets
//   static constexpr const char* default_optimizer;   // what fit's "auto" runs (docs/optimizers.md)
//   // material files (docs/scene-format.md): every field but "model"; parse() finishes `o`
//   static M parse(JsonObject& o);
//   static Json to_json(const M& m);
//   // parameters: names, search box, valid values; a material <-> its full parameter vector.
//   // `prototype` carries the settings that are not parameters (the dipole's components).
//   static std::vector<ParameterInfo> parameters();
//   static std::vector<double> to_vector(const M& m);
//   static M from_vector(const M& prototype, std::span<const double> x);
//   // which parameters the image cannot see given the settings and the fixed values, and why
//   static std::vector<bool> unused(const M& prototype, std::span<const std::optional<double>> fixed);
//   static std::string unused_reason(const M& prototype, const std::string& parameter);
//   // the reference renderer: a shader prepared for one material
//   static std::unique_ptr<const ReferenceShader> reference(const Scene&, const RayScene&, const M&, const
//   RenderOptions&);
//   // the fit's fast path: terms precomputed once per scene, per-candidate constants, a block of pixels
//   using Cache; using Prepared;
//   static std::shared_ptr<const Cache> build_cache(const Scene&, const RayScene&, std::span<const std::uint32_t>
//   pixels,
//                                                   const RenderOptions&);
//   static std::size_t cache_bytes(const Cache&);
//   static Prepared prepare(const Cache&, const M&);
//   // radiance (before exposure) of pixels [begin, begin + count) for each material, under the
//   // ambient radiance ambient[i] (the scene's, or a fit's candidate's): out[i * count + k] for
//   // material i and pixel begin + k
//   static void shade_block(const Cache&, const Scene&, std::span<const M* const>, std::span<const Prepared>,
//                           std::span<const Rgb> ambient, std::size_t begin, std::size_t count,
//                           std::span<Rgb> out);
//   // fit: the cache settings a fit over these parameter ranges needs, and a finer point spacing
//   // (mm) the found material asks for (models without one: nullopt)
//   static void fit_cache_options(RenderOptions&, const std::function<std::pair<double, double>(const std::string&)>&
//   range); static std::optional<double> refined_spacing_mm(const M& found, const RenderOptions&);
//   // warnings about a scene this model will render (to stderr), once per fit or render
//   static void warn_about(const Scene&);
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "matfit/core/color.h"
#include "matfit/core/json_reader.h"
#include "matfit/render/parameters.h"

namespace matfit {

struct Scene;
class RayScene;
struct RenderOptions;
struct SurfaceHit;
struct Vec3;

template <class M>
struct ModelTraits;  // specialised by each model; deliberately never defined

// The reference renderer's view of a material: radiance leaving a hit towards the eye (before
// the scene's exposure), tracing whatever rays it needs.
class ReferenceShader {
public:
    virtual ~ReferenceShader() = default;
    virtual Rgb shade(const SurfaceHit& hit, const Vec3& to_eye) const = 0;
};

// A fit's parameter ranges by name (the box, or [v, v] for a fixed value).
using ParameterRanges = std::function<std::pair<double, double>(const std::string&)>;

}  // namespace matfit
