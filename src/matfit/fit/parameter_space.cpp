#include "matfit/fit/parameter_space.h"

#include <cstdlib>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/json_reader.h"

namespace matfit {

ParameterSpace ParameterSpace::phong() {
    ParameterSpace s;
    s.m_model = "phong";
    // b's lower bound 0.5 deg gives alpha ~ 1.8e4 (a near-mirror highlight); 60 deg gives alpha = 1.
    s.m_params = {{"kd_r", 0.0, 1.0, 0.5, ""}, {"kd_g", 0.0, 1.0, 0.5, ""}, {"kd_b", 0.0, 1.0, 0.5, ""},
                  {"ks", 0.0, 1.0, 0.5, ""},   {"b_deg", 0.5, 60.0, 10.0, "deg"}};
    s.m_fixed.assign(s.m_params.size(), std::nullopt);
    return s;
}

ParameterSpace ParameterSpace::for_model(const std::string& model) {
    if (model == "phong") return phong();
    if (model == "dipole") throw InputError("--model: fitting 'dipole' is not implemented yet (matfit render supports it)");
    throw InputError("--model: unknown model '" + model + "' (expected 'phong')");
}

int ParameterSpace::index_of(const std::string& name) const {
    for (std::size_t i = 0; i < m_params.size(); ++i)
        if (m_params[i].name == name) return static_cast<int>(i);
    return -1;
}

void ParameterSpace::fix(const std::string& name, double value) {
    std::vector<int> targets;
    if (const int i = index_of(name); i >= 0) {
        targets.push_back(i);
    } else {
        for (const char* ch : {"_r", "_g", "_b"})
            if (const int j = index_of(name + ch); j >= 0) targets.push_back(j);
    }
    if (targets.empty()) {
        std::vector<std::string> names;
        for (const auto& p : m_params) names.push_back(p.name);
        std::string msg = "--fix: unknown parameter '" + name + "' for model " + m_model;
        if (const auto s = closest_match(name, names); !s.empty()) msg += "; did you mean '" + s + "'?";
        throw InputError(msg);
    }
    for (int i : targets) {
        const auto& p = m_params[i];
        // Fixed values may lie outside the search box (e.g. ks = 0 is at its edge), but must be valid.
        const bool ok = p.name == "b_deg" ? (value > 0 && value < 90) : value >= 0;
        if (!ok || !std::isfinite(value)) {
            std::ostringstream os;
            os << "--fix: " << p.name << "=" << value << ": expected "
               << (p.name == "b_deg" ? "a highlight angle in (0, 90) degrees" : "a value >= 0");
            throw InputError(os.str());
        }
        m_fixed[i] = value;
    }
}

void ParameterSpace::fix(const std::string& assignment) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == assignment.size())
        throw InputError("--fix: '" + assignment + "': expected NAME=VALUE, e.g. ks=0");
    const std::string value_text = assignment.substr(eq + 1);
    char* end = nullptr;
    const double v = std::strtod(value_text.c_str(), &end);
    if (end == value_text.c_str() || *end != '\0')
        throw InputError("--fix: '" + assignment + "': '" + value_text + "' is not a number");
    fix(assignment.substr(0, eq), v);
}

std::vector<std::size_t> ParameterSpace::free_indices() const {
    std::vector<std::size_t> out;
    for (std::size_t i = 0; i < m_params.size(); ++i)
        if (!m_fixed[i]) out.push_back(i);
    return out;
}

optim::BoxBounds ParameterSpace::free_bounds() const {
    optim::BoxBounds b;
    for (std::size_t i : free_indices()) {
        b.lower.push_back(m_params[i].lower);
        b.upper.push_back(m_params[i].upper);
    }
    return b;
}

std::vector<double> ParameterSpace::free_paper_initial() const {
    std::vector<double> x;
    for (std::size_t i : free_indices()) x.push_back(m_params[i].paper_initial);
    return x;
}

std::vector<double> ParameterSpace::expand(std::span<const double> free) const {
    std::vector<double> full(m_params.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < m_params.size(); ++i) full[i] = m_fixed[i] ? *m_fixed[i] : free[k++];
    MATFIT_CHECK_EQ(k, free.size());
    return full;
}

Material ParameterSpace::to_material(std::span<const double> x) const {
    MATFIT_CHECK_EQ(x.size(), m_params.size());
    PhongMaterial m;
    m.kd = {x[0], x[1], x[2]};
    m.ks = x[3];
    m.highlight_angle_deg = x[4];
    return m;
}

std::vector<double> ParameterSpace::from_material(const Material& mat) const {
    const auto* m = std::get_if<PhongMaterial>(&mat);
    if (!m) throw InputError(std::string("material is of model '") + model_name(mat) + "', expected '" + m_model + "'");
    return {m->kd.r, m->kd.g, m->kd.b, m->ks, m->highlight_angle_deg};
}

}  // namespace matfit
