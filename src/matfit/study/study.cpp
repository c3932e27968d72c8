#include "matfit/study/study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "matfit/core/error.h"
#include "matfit/core/file_util.h"
#include "matfit/fitting/fit.h"

namespace matfit::study {

const std::vector<std::string>& sweepable() {
    static const std::vector<std::string> names = {"replacement",    "crossover",  "mutation",
                                                   "mutation-range", "population", "generations"};
    return names;
}

optim::GaOptions swept(const optim::GaOptions& base, const std::string& name, double v) {
    optim::GaOptions ga = base;
    if (name == "replacement")
        ga.replacement = v;
    else if (name == "crossover")
        ga.crossover = v;
    else if (name == "mutation")
        ga.mutation = v;
    else if (name == "mutation-range")
        ga.mutation_range = v;
    else if (name == "population")
        ga.population = static_cast<int>(std::lround(v));
    else if (name == "generations")
        ga.generations = static_cast<int>(std::lround(v));
    return ga;
}

Sweep parse_sweep(const std::string& spec, const optim::GaOptions& base) {
    const auto eq = spec.find('=');
    Sweep s;
    s.name = spec.substr(0, eq);
    const auto& names = sweepable();
    if (std::find(names.begin(), names.end(), s.name) == names.end()) {
        std::string msg = "--sweep: unknown GA parameter '" + s.name +
                          "' (expected replacement, crossover, mutation, mutation-range, population or generations)";
        if (const auto m = closest_match(s.name, names); !m.empty()) msg += "; did you mean '" + m + "'?";
        throw InputError(msg);
    }
    if (eq == std::string::npos || eq + 1 == spec.size())
        throw InputError("--sweep: '" + spec + "': expected NAME=v1,v2,...");
    std::stringstream ss(spec.substr(eq + 1));
    for (std::string v; std::getline(ss, v, ',');) {
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0' || !std::isfinite(x))
            throw InputError("--sweep: " + s.name + ": '" + v + "' is not a number");
        if ((s.name == "population" || s.name == "generations") && x != std::round(x))
            throw InputError("--sweep: " + s.name + ": " + csv_number(x) + ": expected a whole number");
        if (const std::string err = swept(base, s.name, x).validate(); !err.empty())
            throw InputError("--sweep: " + err);
        s.values.push_back(x);
    }
    return s;
}

std::vector<Job> make_jobs(const std::vector<Sweep>& sweeps, int repeats, std::uint64_t seed) {
    std::vector<Job> jobs;
    for (const auto& s : sweeps)
        for (double v : s.values)
            for (int r = 0; r < repeats; ++r) jobs.push_back({s.name, v, r, seed + static_cast<std::uint64_t>(r)});
    return jobs;
}

Json Record::to_json() const {
    Json pct = Json::array();
    for (const auto& p : percent_errors) pct.push_back(p ? Json(*p) : Json(nullptr));
    return {{"percent_errors", pct},
            {"mean_percent_error", mean_percent_error},
            {"final_error", final_error},
            {"evaluations", evaluations},
            {"seconds", seconds}};
}

Record Record::from_json(const Json& j, const std::string& file) {
    JsonObject o(j, file, "record");
    Record r;
    const Json& pct = o.raw("percent_errors");
    if (!pct.is_array()) o.fail("percent_errors", "expected a list");
    for (const auto& p : pct) {
        if (!p.is_null() && !p.is_number()) o.fail("percent_errors", "expected numbers or null");
        r.percent_errors.push_back(p.is_null() ? std::nullopt : std::optional<double>(p.get<double>()));
    }
    r.mean_percent_error = o.number("mean_percent_error");
    r.final_error = o.number("final_error");
    r.evaluations = o.count("evaluations");
    r.seconds = o.number("seconds");
    o.finish();
    return r;
}

Record run_job(const Problem& p, const Job& job) {
    optim::GaOptions ga = job.sweep == "none" ? p.ga : swept(p.ga, job.sweep, job.value);
    ga.seed = job.seed;
    const optim::TracedObjective traced(p.objective);
    const fitting::SearchOutcome so =
        fitting::run_search(p.plan, p.objective, traced, p.space, p.views, ga, p.init);
    const std::vector<double> best = p.space.expand(so.result.best);
    Record r;
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i : p.space.free_indices()) {
        r.percent_errors.push_back(fitting::percent_error(best[i], p.truth[i]));
        if (r.percent_errors.back()) {
            sum += *r.percent_errors.back();
            ++n;
        }
    }
    r.mean_percent_error = n ? sum / static_cast<double>(n) : 0.0;
    r.final_error = so.result.best_error;
    r.evaluations = so.result.evaluations;
    r.seconds = so.result.seconds;
    return r;
}

std::string csv_header(const ParameterSpace& space) {
    std::string s = "sweep,value,repeat,seed";
    for (std::size_t i : space.free_indices()) s += "," + space.parameters()[i].name + "_percent_error";
    return s + ",mean_percent_error,final_error,evaluations,seconds\n";
}

std::string csv_row(const Job& job, const Record& r) {
    std::ostringstream row;
    row << job.sweep << "," << csv_number(job.value) << "," << job.repeat << "," << job.seed;
    for (const auto& p : r.percent_errors) row << "," << (p ? csv_number(*p) : "");  // empty: a zero truth
    row << "," << csv_number(r.mean_percent_error) << "," << csv_number(r.final_error) << "," << r.evaluations << ","
        << csv_number(r.seconds) << "\n";
    return row.str();
}

double mean(const std::vector<double>& x) {
    double t = 0;
    for (double e : x) t += e;
    return t / static_cast<double>(x.size());
}

double sample_sd(const std::vector<double>& x) {
    const double m = mean(x);
    double t = 0;
    for (double e : x) t += (e - m) * (e - m);
    return x.size() > 1 ? std::sqrt(t / static_cast<double>(x.size() - 1)) : 0.0;
}

std::vector<ConfigurationSummary> summarise(const std::vector<Job>& jobs, const std::vector<Record>& records,
                                            int repeats) {
    MATFIT_CHECK_EQ(jobs.size(), records.size());
    const std::size_t r = static_cast<std::size_t>(repeats);
    std::vector<ConfigurationSummary> out;
    for (std::size_t j0 = 0; j0 + r <= jobs.size(); j0 += r) {
        std::vector<double> means, errs, evals, secs;
        for (std::size_t j = j0; j < j0 + r; ++j) {
            means.push_back(records[j].mean_percent_error);
            errs.push_back(records[j].final_error);
            evals.push_back(static_cast<double>(records[j].evaluations));
            secs.push_back(records[j].seconds);
        }
        out.push_back({jobs[j0].sweep, jobs[j0].value, means.size(), mean(means), sample_sd(means), mean(errs),
                       mean(evals), mean(secs), sample_sd(secs)});
    }
    return out;
}

std::string summary_csv(const std::vector<ConfigurationSummary>& rows) {
    std::ostringstream s;
    s << "sweep,value,fits,mean_percent_error,mean_percent_error_sd,final_error_mean,evaluations_mean,seconds_mean,"
         "seconds_sd\n";
    for (const auto& c : rows)
        s << c.sweep << "," << csv_number(c.value) << "," << c.fits << "," << csv_number(c.mean_percent_error) << ","
          << csv_number(c.mean_percent_error_sd) << "," << csv_number(c.final_error_mean) << "," << csv_number(c.evaluations_mean)
          << "," << csv_number(c.seconds_mean) << "," << csv_number(c.seconds_sd) << "\n";
    return s.str();
}

}  // namespace matfit::study
