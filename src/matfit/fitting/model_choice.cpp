// The model and start a fit is asked for by name (the CLI's --model, --components,
// --entry-transmission, --init; the Python module's keywords of the same names).
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/fitting/fit.h"
#include "matfit/render/material_io.h"

namespace matfit::fitting {

Material fit_model(const std::string& model, const std::string& components, const std::string& entry) {
    std::optional<Material> m = default_material(model);
    if (!m) throw InputError("--model: " + unknown_model_message(model));
    auto* dipole = std::get_if<DipoleMaterial>(&*m);
    if (!dipole && (!components.empty() || !entry.empty()))
        throw InputError(std::string(components.empty() ? "--entry-transmission" : "--components") +
                         ": only the dipole model has components (use --model dipole)");
    if (dipole) {
        if (!components.empty()) {
            std::vector<std::string> names;
            std::stringstream ss(components);
            for (std::string c; std::getline(ss, c, ',');) names.push_back(c);
            if (const std::string err = set_dipole_components(*dipole, names); !err.empty())
                throw InputError("--components: " + err);
        }
        if (!entry.empty() && entry != "fresnel" && entry != "diffuse")
            throw InputError("--entry-transmission: '" + entry + "': expected 'fresnel' or 'diffuse'");
        dipole->diffuse_entry = entry == "diffuse";
    }
    return *m;
}


Init parse_init(const std::string& init) {
    if (init == "paper") return Init::paper;
    if (init == "random") return Init::random;
    throw InputError("--init: '" + init + "': expected 'paper' or 'random'");
}

}  // namespace matfit::fitting
