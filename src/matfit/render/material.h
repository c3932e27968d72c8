// The list of reflectance models (STYLE.md habit 7): a closed set, copied by value into every GA
// individual, every dispatch a visit with no default arm. Adding a model: its header below and
// one entry in `Material` (docs/architecture.md, "Adding a model").
#pragma once

#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "matfit/render/dipole_material.h"
#include "matfit/render/phong_material.h"
#include "matfit/render/plastic_material.h"

namespace matfit {

using Material = std::variant<PhongMaterial, DipoleMaterial, PlasticMaterial>;

// Calls f(std::type_identity<M>{}) for every model M of the list, in order.
template <class F>
void for_each_model(F&& f) {
    [&]<class... M>(std::type_identity<std::variant<M...>>) {
        (f(std::type_identity<M>{}), ...);
    }(std::type_identity<Material>{});
}

const char* model_name(const Material& m);
// Every model's name, in the list's order ("phong", "dipole", "plastic").
std::vector<std::string> model_names();
// A material of the named model with its default values, or nullopt for an unknown name.
std::optional<Material> default_material(const std::string& model);
// "--model: unknown model 'x' (expected 'phong' or 'dipole'); did you mean ...?" without the flag.
std::string unknown_model_message(const std::string& model);

}  // namespace matfit
