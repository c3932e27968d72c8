// The bridge between a model's material and the optimiser's bounded vector: parameter names,
// bounds, the paper's initial values (Table 2), and `--fix NAME=VALUE`.
// Each parameter is published once here with its name (cf. Mitsuba's traverse()).
#pragma once

#include <optional>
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
};

class ParameterSpace {
public:
    // The Phong model: kd_r, kd_g, kd_b in [0, 1], ks in [0, 1], b_deg in [0.5, 60].
    static ParameterSpace phong();
    // By model name ("phong"); throws InputError for an unknown one.
    static ParameterSpace for_model(const std::string& model);

    const std::string& model() const { return m_model; }
    const std::vector<ParameterInfo>& parameters() const { return m_params; }
    std::size_t size() const { return m_params.size(); }

    // Holds a parameter at a value; "kd" fixes kd_r, kd_g and kd_b together.
    // Throws InputError for an unknown name or a value outside the parameter's valid range.
    void fix(const std::string& name, double value);
    // Parses "NAME=VALUE" (the --fix flag).
    void fix(const std::string& assignment);
    bool is_fixed(std::size_t i) const { return m_fixed[i].has_value(); }

    // The free parameters, in order: what the optimiser searches.
    std::vector<std::size_t> free_indices() const;
    optim::BoxBounds free_bounds() const;
    std::vector<double> free_paper_initial() const;

    // Full vector (every parameter) from the free one, with the fixed values filled in.
    std::vector<double> expand(std::span<const double> free) const;
    Material to_material(std::span<const double> full) const;
    std::vector<double> from_material(const Material& m) const;  // full vector

    // Index by name, or -1.
    int index_of(const std::string& name) const;

private:
    std::string m_model;
    std::vector<ParameterInfo> m_params;
    std::vector<std::optional<double>> m_fixed;
};

}  // namespace matfit
