// The bridge between a model's material and the optimiser's bounded vector: parameter names,
// bounds, the paper's initial values (Table 2), and `--fix NAME=VALUE`.
// Each parameter is published once here with its name (cf. Mitsuba's traverse()).
#pragma once

#include <optional>
#include <utility>
#include <span>
#include <string>
#include <vector>

#include "matfit/optim/objective.h"
#include "matfit/render/material.h"

namespace matfit {

struct ParameterInfo {
    std::string name;      // as in material files and --fix: kd_r, ks, b_deg, ...
    double lower, upper;   // search bounds, physical units
    double paper_initial;  // the paper's Table 2
    std::string unit;      // for reports
    bool log = false;      // searched as ln(value): coefficients that span decades
};

class ParameterSpace {
public:
    // The Phong model: kd_r, kd_g, kd_b in [0, 1], ks in [0, 1], b_deg in [0.5, 60].
    static ParameterSpace phong();
    // The translucent model (paper section 3.1.2): eta [1, 2], g [-0.9, 0.9], sigma_s_{r,g,b}
    // [0.01, 100] and sigma_a_{r,g,b} [1e-4, 10] per mm (searched in log space), b_deg [0.5, 60].
    // `components` supplies the components and entry convention of every material it builds;
    // parameters that none of its components uses are left out of the search (unused()).
    static ParameterSpace dipole(const DipoleMaterial& components = {});
    // By model name ("phong", "dipole"); throws InputError for an unknown one.
    static ParameterSpace for_model(const std::string& model);

    const std::string& model() const { return m_model; }
    // Adds a global scale of the candidates' radiance, "exposure" in [0.05, 20] (searched as its
    // logarithm, starting at 1), for photographs of unknown exposure (--fit-exposure). It is not a
    // material parameter: to_material ignores it, from_material gives 1.
    void add_exposure();
    // The candidates' radiance scale of a full vector: its exposure, or 1 without one.
    double exposure(std::span<const double> full) const { return m_exposure ? full[*m_exposure] : 1.0; }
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

private:
    std::string m_model;
    std::vector<ParameterInfo> m_params;
    std::vector<std::optional<double>> m_fixed;
    std::vector<bool> m_unused;
    DipoleMaterial m_components;  // dipole: components and entry convention of built materials
    std::optional<std::size_t> m_exposure;
};

}  // namespace matfit
