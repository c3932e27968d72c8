#include "matfit/fit/parameter_space.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/json_reader.h"
#include "matfit/render/material_io.h"
#include "matfit/render/renderer.h"

namespace matfit {

ParameterSpace ParameterSpace::for_material(const Material& prototype) {
    ParameterSpace s;
    s.m_prototype = prototype;
    std::visit(
        [&](const auto& m) {
            using Traits = ModelTraits<std::decay_t<decltype(m)>>;
            s.m_model = Traits::name;
            s.m_params = Traits::parameters();
        },
        prototype);
    s.m_material_size = s.m_params.size();
    s.m_fixed.assign(s.m_params.size(), std::nullopt);
    s.m_unused.assign(s.m_params.size(), false);
    s.update_unused();
    return s;
}

ParameterSpace ParameterSpace::for_model(const std::string& model) {
    const std::optional<Material> m = default_material(model);
    if (!m) throw InputError("--model: " + unknown_model_message(model));
    return for_material(*m);
}

// Parameters the prototype's settings and the values fixed so far make irrelevant are held at
// their paper value; a parameter that becomes relevant again is free again.
void ParameterSpace::update_unused() {
    std::vector<std::optional<double>> by_user(m_material_size);
    for (std::size_t i = 0; i < m_material_size; ++i)
        if (!m_unused[i]) by_user[i] = m_fixed[i];
    const std::vector<bool> unused = std::visit(
        [&](const auto& m) { return ModelTraits<std::decay_t<decltype(m)>>::unused(m, by_user); }, m_prototype);
    MATFIT_CHECK_EQ(unused.size(), m_material_size);
    for (std::size_t i = 0; i < m_material_size; ++i) {
        if (unused[i] && !m_unused[i]) m_fixed[i] = m_params[i].paper_initial;
        if (!unused[i] && m_unused[i]) m_fixed[i].reset();
        m_unused[i] = unused[i];
    }
}

void ParameterSpace::configure(RenderOptions& options) const {
    std::visit(
        [&](const auto& m) {
            ModelTraits<std::decay_t<decltype(m)>>::fit_cache_options(options,
                                                                      [&](const std::string& n) { return range(n); });
        },
        m_prototype);
    if (m_ambient) options.ambient_terms = true;  // the candidates bring ambient light the scene may not have
}

void ParameterSpace::fix_all(const Material& m) {
    const std::vector<double> x = from_material(m);
    for (std::size_t i = 0; i < m_material_size; ++i)
        if (!m_unused[i]) m_fixed[i] = x[i];
}

void ParameterSpace::add_exposure(std::size_t views) {
    if (m_exposure) return;
    MATFIT_CHECK_LE(1u, views);
    m_exposure = m_params.size();
    m_exposures = views;
    for (std::size_t v = 0; v < views; ++v) {
        const std::string name = v == 0 ? "exposure" : "exposure_" + std::to_string(v + 1);
        m_params.push_back({name, 0.05, 20.0, 1.0, "", true, ValueRange{0, kInfinity, true, true, "an exposure"}});
        m_fixed.push_back(std::nullopt);
        m_unused.push_back(false);
    }
}

void ParameterSpace::add_ambient(double upper, double start) {
    if (m_ambient) return;
    m_ambient = m_params.size();
    for (const char* ch : {"_r", "_g", "_b"}) {
        m_params.push_back({std::string("ambient") + ch, 0.0, upper, start, "", false,
                            ValueRange{0, kInfinity, false, true, "an ambient radiance"}});
        m_fixed.push_back(std::nullopt);
        m_unused.push_back(false);
    }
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
        if (!p.valid.contains(value)) {
            std::ostringstream os;
            os << "--fix: " << p.name << "=" << value << ": expected " << p.valid.describe();
            throw InputError(os.str());
        }
        if (m_unused[i]) {
            const std::string why = std::visit(
                [&](const auto& m) { return ModelTraits<std::decay_t<decltype(m)>>::unused_reason(m, p.name); },
                m_prototype);
            throw InputError("--fix: " + why);
        }
        m_fixed[i] = value;
        update_unused();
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
    MATFIT_CHECK_EQ(x.size(), m_params.size());  // (an exposure or ambient, if any, come last: not the material's)
    return std::visit(
        [&](const auto& proto) -> Material {
            return ModelTraits<std::decay_t<decltype(proto)>>::from_vector(proto, x.first(m_material_size));
        },
        m_prototype);
}

std::vector<double> ParameterSpace::from_material(const Material& mat) const {
    if (mat.index() != m_prototype.index())
        throw InputError(std::string("material is of model '") + model_name(mat) + "', expected '" + m_model + "'");
    std::vector<double> x =
        std::visit([](const auto& m) { return ModelTraits<std::decay_t<decltype(m)>>::to_vector(m); }, mat);
    // The parameters that are not the material's: an exposure of 1, the ambient's start.
    for (std::size_t i = m_material_size; i < m_params.size(); ++i)
        x.push_back(m_exposure && i >= *m_exposure && i < *m_exposure + m_exposures ? 1.0 : m_params[i].paper_initial);
    return x;
}

}  // namespace matfit
