#include "matfit/fitting/plan.h"

#include "matfit/core/error.h"

namespace matfit::fitting {
namespace {

std::string default_optimizer(const ParameterSpace& space) {
    return std::visit(
        [](const auto& m) -> std::string { return ModelTraits<std::decay_t<decltype(m)>>::default_optimizer; },
        space.prototype());
}

// Variable projection solves Phong's kd and ks for each b (fit/phong_linear.h): it needs exactly
// them free; plastic's kd (with ks and an ambient, free or fixed) for each alpha and eta
// (fit/plastic_linear.h): it needs kd free and no exposure.
bool varpro_can_search(const ParameterSpace& space) {
    if (std::holds_alternative<PhongMaterial>(space.prototype())) return space.free_indices().size() == 5;
    if (std::holds_alternative<PlasticMaterial>(space.prototype())) {
        if (space.index_of("exposure") >= 0) return false;
        for (const char* kd : {"kd_r", "kd_g", "kd_b"})
            if (space.is_fixed(static_cast<std::size_t>(space.index_of(kd)))) return false;
        for (const char* a : {"ambient_r", "ambient_g", "ambient_b"})
            if (const int i = space.index_of(a); i >= 0 && space.is_fixed(static_cast<std::size_t>(i))) return false;
        return true;
    }
    return false;
}

}  // namespace

std::size_t SearchPlan::global_budget(std::size_t budget) const { return local ? budget * 2 / 3 : budget; }

std::size_t SearchPlan::local_budget(std::size_t used) const {
    if (max_evaluations == 0) return kLocalBudget;
    return max_evaluations > used ? max_evaluations - used : 0;
}

SearchPlan plan_search(const std::string& requested, const ParameterSpace& space, std::size_t max_evaluations) {
    SearchPlan plan;
    const bool automatic = requested == "auto";
    const std::string optimizer = automatic ? default_optimizer(space) : requested;
    const auto plus = optimizer.find('+');
    const std::string first = optimizer.substr(0, plus);
    const std::string second = plus == std::string::npos ? "" : optimizer.substr(plus + 1);
    const bool first_local = first == "bobyqa" || first == "nelder-mead";
    const bool ok = (first == "ga" || first == "cmaes" || first == "de" || first == "varpro" ||
                     (first_local && plus == std::string::npos)) &&
                    (plus == std::string::npos || second == "bobyqa" || second == "nelder-mead");
    if (!ok)
        throw InputError("--optimizer: '" + optimizer +
                         "': expected ga, cmaes, de, varpro, bobyqa, nelder-mead, or ga, cmaes, de or varpro followed "
                         "by +bobyqa or +nelder-mead");
    plan.global = first == "ga"       ? Global::ga
                  : first == "cmaes"  ? Global::cmaes
                  : first == "de"     ? Global::de
                  : first == "varpro" ? Global::varpro
                                      : Global::none;
    if (first_local)
        plan.local = optim::local_method_from_name(first);
    else if (!second.empty())
        plan.local = optim::local_method_from_name(second);
    plan.name = optimizer;
    plan.max_evaluations = max_evaluations > 0 ? max_evaluations : automatic ? kAutoBudget : 0;
    plan.automatic = automatic;

    if (plan.global == Global::varpro && !varpro_can_search(space)) {
        if (!automatic)
            throw InputError(
                "--optimizer: varpro solves the linear parameters and searches the others: it needs the phong "
                "model with kd, ks and b_deg all free and nothing else, or the plastic model with kd free (not "
                "with --fit-exposure)");
        plan.global = Global::ga;  // a Phong parameter fixed (a Lambertian fit: ks = 0), a kd fixed, --fit-exposure
        plan.name = "ga+bobyqa";
    }
    return plan;
}

}  // namespace matfit::fitting
