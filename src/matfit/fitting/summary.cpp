// What a fit reports: result.json, the printed table, history.csv and trace.csv.
#include <cstdio>
#include <sstream>

#include "matfit/core/file_util.h"
#include "matfit/core/format.h"
#include "matfit/core/parallel.h"
#include "matfit/fitting/fit.h"
#include "matfit/render/material_io.h"

namespace matfit::fitting {
Json FitSummary::to_json() const {
    const auto& params = space.parameters();
    Json res;
    res["model"] = space.model();
    res["material"] = material_to_json(material);
    res["unused"] = Json::array();
    for (std::size_t i = 0; i < params.size(); ++i) {
        res["parameters"][params[i].name] = best[i];
        if (space.is_unused(i))
            res["unused"].push_back(params[i].name);
        else if (space.is_fixed(i))
            res["fixed"][params[i].name] = best[i];
    }
    if (cache_bytes) res["cache_mib"] = static_cast<double>(cache_bytes) / (1 << 20);
    res["peak_rss_mib"] = peak_rss_mib;
    res["final_error"] = final_error;
    res["evaluations"] = evaluations;
    res["generations"] = generations;
    res["stop_reason"] = termination_name(termination);
    res["seconds"] = seconds;
    res["setup_seconds"] = setup_seconds;
    res["pixels"] = pixels;
    res["scene"] = scene_file;
    res["target"] = target_file;
    res["target_range"] = target_ldr ? "ldr" : "hdr";
    res["target_encoding"] = target_encoded ? "srgb" : "linear";
    res["clipped_pixels"] = clipped_pixels;  // object pixels of the target at >= 99% of full scale
    res["clipped_pixels_used"] = options.keep_clipped;
    if (!mask_file.empty()) res["mask"] = mask_file;
    if (views.size() > 1) {  // a multi-view fit: the first view is also scene/target above
        res["views"] = Json::array();
        for (const ViewSummary& v : views) {
            Json j{{"scene", v.scene_file}, {"target", v.target_file}, {"pixels", v.pixels},
                   {"clipped_pixels", v.clipped_pixels}, {"weight", v.weight}, {"error", v.error},
                   {"cache_mib", static_cast<double>(v.cache_bytes) / (1 << 20)}};
            if (!v.mask_file.empty()) j["mask"] = v.mask_file;
            res["views"].push_back(j);
        }
    }
    res["samples_per_pixel"] = options.render.samples_per_pixel;
    res["threads"] = options.threads > 0 ? options.threads : hardware_threads();
    const optim::GaOptions& ga = options.ga;
    res["optimizer"] = {{"method", plan.name},
                        {"requested", options.optimizer},
                        {"max_evaluations", plan.max_evaluations},
                        {"init", options.init == Init::paper ? "paper" : "random"},
                        {"population", ga.population},
                        {"generations", ga.generations},
                        {"replacement", ga.replacement},
                        {"crossover", ga.crossover},
                        {"mutation", ga.mutation},
                        {"mutation_range", ga.mutation_range},
                        {"target_error", ga.target_error},
                        {"time_limit_s", ga.time_limit_s},
                        {"seed", ga.seed}};
    if (evolution_runs > 0) res["optimizer"]["runs"] = evolution_runs;
    if (refinement)
        res["optimizer"]["refinement"] = {
            {"spacing_mm", refinement->spacing_mm},   {"setup_seconds", refinement->setup_seconds},
            {"evaluations", refinement->evaluations}, {"start_error", refinement->start_error},
            {"final_error", refinement->final_error}, {"stop_reason", refinement->stop_reason}};
    if (profile_polish)
        res["optimizer"]["profile_polish"] = {{"start_error", profile_polish->start_error},
                                              {"profile_error", profile_polish->profile_error},
                                              {"evaluations", profile_polish->evaluations},
                                              {"final_error", profile_polish->final_error},
                                              {"stop_reason", profile_polish->stop_reason}};
    if (polish)
        res["optimizer"]["local"] = {{"method", optim::local_method_name(*plan.local)},
                                     {"evaluations", polish->evaluations},
                                     {"start_error", polish->start_error},
                                     {"final_error", polish->best_error},
                                     {"stop_reason", polish->stop_reason},
                                     {"seconds", polish->seconds}};
    {
        Json& u = res["uncertainty"];
        u["noise_model"] =
            "noise only: independent Gaussian noise per display channel (R'G'B'), linearised least squares; it does "
            "not see a model-data difference (see interval)";
        u["pixel_sigma"] = uncertainty.pixel_sigma;
        u["residual_sigma"] = uncertainty.residual_sigma;
        u["evaluations"] = uncertainty.evaluations;
        u["unconstrained"] = Json::array();
        for (const auto& p : uncertainty.parameters) {
            Json& q = u["parameters"][p.name];
            q["sigma"] = p.sigma ? Json(*p.sigma) : Json(nullptr);
            q["relative"] = p.relative ? Json(*p.relative) : Json(nullptr);
            q["constrained"] = p.constrained;
            if (!p.correlated_with.empty()) {
                q["correlated_with"] = p.correlated_with;
                q["correlation"] = p.correlation;
            }
            if (!p.constrained) u["unconstrained"].push_back(p.name);
        }
    }
    if (intervals) {
        Json& iv = res["interval"];
        iv["method"] = "profile likelihood (Raue et al. 2009): f_min + threshold";
        iv["model_error"] = intervals->model_error;
        iv["threshold"] = intervals->threshold;
        iv["model_threshold"] = intervals->model_threshold;
        iv["noise_threshold"] = intervals->noise_threshold;
        iv["evaluations"] = intervals->evaluations;
        iv["seconds"] = intervals->seconds;
        iv["wide"] = Json::array();
        for (const auto& p : intervals->parameters) {
            iv["parameters"][p.name] = {{"low", p.low ? Json(*p.low) : Json("unbounded")},
                                        {"high", p.high ? Json(*p.high) : Json("unbounded")}};
            if (p.wide) iv["wide"].push_back(p.name);
        }
    }
    if (!truth.empty()) {
        double pct_sum = 0;
        int pct_n = 0;
        for (std::size_t i = 0; i < params.size(); ++i) {
            if (space.is_unused(i)) continue;
            res["truth"][params[i].name] = truth[i];
            if (const auto pct = percent_error(best[i], truth[i])) {
                res["percent_error"][params[i].name] = *pct;
                if (!space.is_fixed(i)) {
                    pct_sum += *pct;
                    ++pct_n;
                }
            } else {
                res["percent_error"][params[i].name] = nullptr;  // undefined for a zero truth
                res["absolute_error"][params[i].name] = std::abs(best[i]);
            }
        }
        if (pct_n) res["mean_percent_error"] = pct_sum / pct_n;
    }
    return res;
}

std::string FitSummary::brief_report() const {
    const auto& params = space.parameters();
    // The profile interval of parameter i, if one was computed.
    auto interval_of = [&](std::size_t i) -> const ParameterInterval* {
        if (!intervals) return nullptr;
        for (const auto& p : intervals->parameters)
            if (p.name == params[i].name) return &p;
        return nullptr;
    };
    auto side = [](const std::optional<double>& v) { return v ? format(" %12.6g", *v) : format(" %12s", "unbounded"); };
    std::string s;
    s += format("%-9s %12s", "param", "fit");
    if (intervals) s += format(" %12s %12s", "low", "high");
    if (!truth.empty()) s += format(" %12s %10s", "truth", "error %");
    s += "\n";
    for (std::size_t i = 0; i < params.size(); ++i) {
        if (space.is_unused(i)) {
            s += format("%-9s %12s\n", params[i].name.c_str(), "unused");
            continue;
        }
        s += format("%-9s %12.6g", params[i].name.c_str(), best[i]);
        if (intervals) {
            if (const ParameterInterval* iv = interval_of(i))
                s += side(iv->low) + side(iv->high);
            else
                s += format(" %12s %12s", "", "");
        }
        if (!truth.empty()) {
            s += format(" %12.6g", truth[i]);
            if (space.is_fixed(i))
                s += format(" %10s", "fixed");
            else if (const auto pct = percent_error(best[i], truth[i]))
                s += format(" %10.3f", *pct);
            else
                s += format(" %10s", "n/a");
        }
        s += "\n";
    }
    s += format("image error %.6e after %zu evaluations, %d generations (%s), %.2f s (+%.2f s set-up), %zu pixels\n",
                final_error, evaluations, generations, termination_name(termination), seconds, setup_seconds, pixels);
    if (views.size() > 1)
        for (std::size_t v = 0; v < views.size(); ++v)
            s += format("  view %zu: %s, %zu pixels, weight %.3g, error %.6e\n", v + 1, views[v].target_file.c_str(),
                        views[v].pixels, views[v].weight, views[v].error);
    if (intervals) {
        std::string wide;
        for (const auto& p : intervals->parameters)
            if (p.wide) wide += (wide.empty() ? "" : ", ") + p.name;
        s += format("intervals: profile likelihood at a model error of %.3g (%zu evaluations, %.2f s)\n",
                    intervals->model_error, intervals->evaluations, intervals->seconds);
        if (!wide.empty()) s += "interval wider than 10% of the value: " + wide + "\n";
    }
    std::string loose;
    for (const auto& p : uncertainty.parameters)
        if (!p.constrained) loose += (loose.empty() ? "" : ", ") + p.name;
    if (!loose.empty())
        s += "barely constrained even by the noise alone (see uncertainty in result.json): " + loose + "\n";
    return s;
}

std::string FitSummary::history_csv() const {
    std::ostringstream csv;
    csv << "generation,evaluations,seconds,best_error,mean_error";
    for (const auto& p : space.parameters()) csv << "," << p.name;
    csv << "\n";
    for (const auto& g : history) {
        csv << g.generation << "," << g.evaluations << "," << csv_number(g.seconds) << "," << csv_number(g.best_error)
            << "," << csv_number(g.mean_error);
        for (double v : space.expand(g.best)) csv << "," << csv_number(v);
        csv << "\n";
    }
    return csv.str();
}

std::string FitSummary::trace_csv() const {
    std::ostringstream tr;  // every improvement of the best so far, whatever the method
    tr << "evaluation,seconds,error";
    for (const auto& p : space.parameters()) tr << "," << p.name;
    tr << "\n";
    for (const auto& e : trace) {
        tr << e.evaluation << "," << csv_number(e.seconds) << "," << csv_number(e.error);
        for (double v : space.expand(e.x)) tr << "," << csv_number(v);
        tr << "\n";
    }
    return tr.str();
}

}  // namespace matfit::fitting
