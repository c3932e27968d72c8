#include "matfit/fitting/plan.h"

#include "matfit/core/error.h"

namespace matfit::fitting {
namespace {

std::string default_optimizer(const ParameterSpace& space) {
    return std::visit(
        [](const auto& m) -> std::string { return ModelTraits<std::decay_t<decltype(m)>>::default_optimizer; },
        space.prototype());
}

// Variable projection (fit/phong_linear.h) solves Phong's kd and ks for each b: it needs exactly them free.
bool varpro_can_search(const ParameterSpace& space) {
    return std::holds_alternative<PhongMaterial>(space.prototype()) && space.free_indices().size() == 5;
}

}  // namespace

std::size_t SearchPlan::global_budget(std::size_t budget) const { return local ? budget * 2 / 3 : budget; }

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
                "--optimizer: varpro solves kd and ks linearly and searches b: it needs the phong model with "
                "kd, ks and b_deg all free and nothing else (not with --fit-exposure)");
        plan.global = Global::ga;  // a Phong parameter fixed (a Lambertian fit: ks = 0) or --fit-exposure
        plan.name = "ga+bobyqa";
    }
    return plan;
}

}  // namespace matfit::fitting
