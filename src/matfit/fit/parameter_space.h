// The bridge between a model's material and the optimiser's bounded vector: parameter names,
// bounds, the paper's initial values (Table 2), and `--fix NAME=VALUE`. Each model publishes its
// parameters once (ModelTraits<M>::parameters, render/model.h); this class is the same for all.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "matfit/optim/objective.h"
#include "matfit/render/material.h"
#include "matfit/render/parameters.h"

namespace matfit {

struct RenderOptions;

class ParameterSpace {
public:
    // The space of `prototype`'s model. The prototype supplies what is not a parameter (the
    // dipole's components and entry convention) to every material the space builds; parameters
    // that it makes irrelevant are left out of the search (is_unused()).
    static ParameterSpace for_material(const Material& prototype);
    // By model name ("phong", "dipole"), default settings; throws InputError for an unknown one.
    static ParameterSpace for_model(const std::string& model);
    // Shorthands: the Phong model (kd_r, kd_g, kd_b, ks in [0, 1], b_deg in [0.5, 60]) and the
    // translucent one (eta [1, 2], g [-0.9, 0.9], sigma_s_{r,g,b} [0.01, 100] and sigma_a_{r,g,b}
    // [1e-4, 10] per mm searched in log space, b_deg [0.5, 60]).
    static ParameterSpace phong() { return for_material(PhongMaterial{}); }
    static ParameterSpace dipole(const DipoleMaterial& components = {}) { return for_material(components); }

    const std::string& model() const { return m_model; }
    // A material of the model with the space's settings (its parameters at their defaults).
    const Material& prototype() const { return m_prototype; }
    // Adds a global scale of the candidates' radiance, "exposure" in [0.05, 20] (searched as its
    // logarithm, starting at 1), for photographs of unknown exposure (--fit-exposure); with several
    // views one per view, "exposure", "exposure_2", ... It is not a material parameter:
    // to_material ignores it, from_material gives 1.
    void add_exposure(std::size_t views = 1);
    // The candidates' radiance scale of a full vector in view `view`: its exposure, or 1 without one.
    double exposure(std::span<const double> full, std::size_t view = 0) const {
        return m_exposure ? full[*m_exposure + std::min(view, m_exposures - 1)] : 1.0;
    }
    // Adds the RGB radiance of a uniform ambient light, "ambient_r", "ambient_g", "ambient_b" in
    // [0, upper] starting at `start` (--fit-ambient): it replaces the scene's ambient for the
    // candidates. Not a material parameter either.
    void add_ambient(double upper, double start = 0);
    bool has_ambient() const { return m_ambient.has_value(); }
    // The candidates' ambient radiance of a full vector, or nullopt without --fit-ambient.
    std::optional<Rgb> ambient(std::span<const double> full) const {
        if (!m_ambient) return std::nullopt;
        return Rgb(full[*m_ambient], full[*m_ambient + 1], full[*m_ambient + 2]);
    }
    const std::vector<ParameterInfo>& parameters() const { return m_params; }
    std::size_t size() const { return m_params.size(); }

    // Holds a parameter at a value; "kd" fixes kd_r, kd_g and kd_b together.
    // Throws InputError for an unknown name or a value outside the parameter's valid range.
    void fix(const std::string& name, double value);
    // Parses "NAME=VALUE" (the --fix flag).
    void fix(const std::string& assignment);
    bool is_fixed(std::size_t i) const { return m_fixed[i].has_value(); }
    // Not used by the chosen components (held at the paper's initial value, not searched).
    bool is_unused(std::size_t i) const { return m_unused[i]; }

    // The free parameters, in order: what the optimiser searches.
    std::vector<std::size_t> free_indices() const;
    // The optimiser's box and start, in search coordinates (ln of log-scale parameters).
    optim::BoxBounds free_bounds() const;
    std::vector<double> free_paper_initial() const;

    // Full vector (every parameter, physical units) from the free one in search coordinates, with
    // the fixed values filled in.
    std::vector<double> expand(std::span<const double> free) const;
    // The range a parameter can take in this fit: its bounds, or [v, v] when fixed.
    std::pair<double, double> range(const std::string& name) const;
    Material to_material(std::span<const double> full) const;
    std::vector<double> from_material(const Material& m) const;  // full vector

    // Index by name, or -1.
    int index_of(const std::string& name) const;
    // Holds every parameter at `m`'s values (the space of one known material: compare).
    void fix_all(const Material& m);
    // The render options a fit over this space needs (the translucent tables' eta range).
    void configure(RenderOptions& options) const;

private:
    void update_unused();

    std::string m_model;
    Material m_prototype;
    std::vector<ParameterInfo> m_params;
    std::vector<std::optional<double>> m_fixed;
    std::vector<bool> m_unused;
    std::size_t m_material_size = 0;  // the model's parameters, before any exposure
    std::optional<std::size_t> m_exposure;  // index of the first view's exposure (the others follow)
    std::size_t m_exposures = 0;
    std::optional<std::size_t> m_ambient;  // index of ambient_r (g and b follow)
};

}  // namespace matfit
