#include "matfit/fit/parameter_space.h"

#include <cmath>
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
    s.m_unused.assign(s.m_params.size(), false);
    return s;
}

ParameterSpace ParameterSpace::dipole(const DipoleMaterial& components) {
    ParameterSpace s;
    s.m_model = "dipole";
    s.m_components = components;
    // Table 2 starts: eta 1.3, g 0, sigma 1 per mm, b 10 deg. The coefficient boxes cover the
    // measured media of Jensen et al. 2001 (sigma_s' 0.07-21 per mm, sigma_a 0.0002-2.3 per mm).
    s.m_params = {{"eta", 1.0, 2.0, 1.3, ""},
                  {"g", -0.9, 0.9, 0.0, ""},
                  {"sigma_s_r", 0.01, 100.0, 1.0, "1/mm", true},
                  {"sigma_s_g", 0.01, 100.0, 1.0, "1/mm", true},
                  {"sigma_s_b", 0.01, 100.0, 1.0, "1/mm", true},
                  {"sigma_a_r", 1e-4, 10.0, 1.0, "1/mm", true},
                  {"sigma_a_g", 1e-4, 10.0, 1.0, "1/mm", true},
                  {"sigma_a_b", 1e-4, 10.0, 1.0, "1/mm", true},
                  {"b_deg", 0.5, 60.0, 10.0, "deg"}};
    s.m_fixed.assign(s.m_params.size(), std::nullopt);
    s.m_unused.assign(s.m_params.size(), false);
    const bool medium = components.multiple || components.single;
    for (std::size_t i = 1; i < 8; ++i) s.m_unused[i] = !medium;  // g and the coefficients
    s.m_unused[8] = !components.specular;                          // b only shapes the highlight
    for (std::size_t i = 0; i < s.m_params.size(); ++i)
        if (s.m_unused[i]) s.m_fixed[i] = s.m_params[i].paper_initial;
    return s;
}

ParameterSpace ParameterSpace::for_model(const std::string& model) {
    if (model == "phong") return phong();
    if (model == "dipole") return dipole();
    std::string msg = "--model: unknown model '" + model + "' (expected 'phong' or 'dipole')";
    if (const auto s = closest_match(model, {"phong", "dipole"}); !s.empty()) msg += "; did you mean '" + s + "'?";
    throw InputError(msg);
}

void ParameterSpace::add_exposure() {
    if (m_exposure) return;
    m_exposure = m_params.size();
    m_params.push_back({"exposure", 0.05, 20.0, 1.0, "", true});
    m_fixed.push_back(std::nullopt);
    m_unused.push_back(false);
}

std::pair<double, double> ParameterSpace::range(const std::string& name) const {
    const int i = index_of(name);
    MATFIT_CHECK(i >= 0);
    if (m_fixed[i]) return {*m_fixed[i], *m_fixed[i]};
    return {m_params[i].lower, m_params[i].upper};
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
        const char* expected = nullptr;
        if (p.name == "b_deg") {
            if (!(value > 0 && value < 90)) expected = "a highlight angle in (0, 90) degrees";
        } else if (p.name == "eta") {
            if (!(value >= 1)) expected = "a relative index of refraction >= 1";
        } else if (p.name == "g") {
            if (!(value > -1 && value < 1)) expected = "a mean cosine in (-1, 1)";
        } else if (p.name.rfind("sigma_s", 0) == 0) {
            if (!(value > 0)) expected = "a scattering coefficient > 0 (per mm)";
        } else if (p.name.rfind("sigma_a", 0) == 0) {
            if (!(value > 0)) expected = "an absorption coefficient > 0 (per mm)";
        } else if (!(value >= 0)) {
            expected = "a value >= 0";
        }
        if (expected || !std::isfinite(value)) {
            std::ostringstream os;
            os << "--fix: " << p.name << "=" << value << ": expected " << (expected ? expected : "a finite value");
            throw InputError(os.str());
        }
        if (m_unused[i]) {
            if (m_model == "phong") throw InputError("--fix: b_deg is not used when ks = 0 (a Lambertian fit)");
            throw InputError("--fix: " + p.name + " is not used by the chosen components (" +
                             (p.name == "b_deg" ? std::string("add 'specular'") : std::string("add 'multiple' or 'single'")) + ")");
        }
        m_fixed[i] = value;
        // Phong with ks = 0 is Lambertian: the highlight angle no longer changes the image.
        if (m_model == "phong" && p.name == "ks" && value == 0)
            if (const int b = index_of("b_deg"); b >= 0 && !m_fixed[static_cast<std::size_t>(b)]) {
                m_unused[static_cast<std::size_t>(b)] = true;
                m_fixed[static_cast<std::size_t>(b)] = m_params[static_cast<std::size_t>(b)].paper_initial;
            }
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
        const auto& p = m_params[i];
        b.lower.push_back(p.log ? std::log(p.lower) : p.lower);
        b.upper.push_back(p.log ? std::log(p.upper) : p.upper);
        b.log_scale.push_back(p.log);
    }
    return b;
}

std::vector<double> ParameterSpace::free_paper_initial() const {
    std::vector<double> x;
    for (std::size_t i : free_indices())
        x.push_back(m_params[i].log ? std::log(m_params[i].paper_initial) : m_params[i].paper_initial);
    return x;
}

std::vector<double> ParameterSpace::expand(std::span<const double> free) const {
    std::vector<double> full(m_params.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < m_params.size(); ++i) {
        if (m_fixed[i]) {
            full[i] = *m_fixed[i];
        } else {
            MATFIT_CHECK_LT(k, free.size());
            full[i] = m_params[i].log ? std::exp(free[k]) : free[k];
            ++k;
        }
    }
    MATFIT_CHECK_EQ(k, free.size());
    return full;
}

Material ParameterSpace::to_material(std::span<const double> x) const {
    MATFIT_CHECK_EQ(x.size(), m_params.size());  // (an exposure, if any, comes last and is not the material's)
    if (m_model == "dipole") {
        DipoleMaterial m = m_components;
        m.eta = x[0];
        m.g = x[1];
        m.sigma_s = {x[2], x[3], x[4]};
        m.sigma_a = {x[5], x[6], x[7]};
        m.highlight_angle_deg = x[8];
        return m;
    }
    PhongMaterial m;
    m.kd = {x[0], x[1], x[2]};
    m.ks = x[3];
    m.highlight_angle_deg = x[4];
    return m;
}

std::vector<double> ParameterSpace::from_material(const Material& mat) const {
    if (m_model == "dipole") {
        const auto* m = std::get_if<DipoleMaterial>(&mat);
        if (!m) throw InputError(std::string("material is of model '") + model_name(mat) + "', expected 'dipole'");
        std::vector<double> x{m->eta, m->g, m->sigma_s.r, m->sigma_s.g, m->sigma_s.b, m->sigma_a.r, m->sigma_a.g,
                              m->sigma_a.b, m->highlight_angle_deg};
        if (m_exposure) x.push_back(1.0);
        return x;
    }
    const auto* m = std::get_if<PhongMaterial>(&mat);
    if (!m) throw InputError(std::string("material is of model '") + model_name(mat) + "', expected '" + m_model + "'");
    std::vector<double> x{m->kd.r, m->kd.g, m->kd.b, m->ks, m->highlight_angle_deg};
    if (m_exposure) x.push_back(1.0);
    return x;
}

}  // namespace matfit
