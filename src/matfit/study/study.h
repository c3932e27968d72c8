// The paper's section 3.3 experiment on any scene (matfit study): for each value of each swept GA
// setting, R fits with seeds seed, seed + 1, ... (the same seeds for every configuration, so
// configurations are compared on common random numbers), all on one target and one shading cache.
// A job is one (configuration, repeat); its record is what the fit found; the summary is the mean
// and standard deviation over a configuration's repeats. How the jobs are spread (MPI ranks) and
// where they are written is the caller's.
#pragma once

#include <span>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "matfit/core/json_reader.h"
#include "matfit/fitting/search.h"

namespace matfit::study {

// The GA settings a study may sweep, as the CLI names them.
const std::vector<std::string>& sweepable();

struct Sweep {
    std::string name;  // one of sweepable(), or "none": the given settings alone
    std::vector<double> values;
};
// "NAME=v1,v2,...": InputError naming --sweep for an unknown setting, a bad number, a fractional
// population or generation count, or a value the GA refuses.
Sweep parse_sweep(const std::string& spec, const optim::GaOptions& base);
// The GA settings of one value of a sweep.
optim::GaOptions swept(const optim::GaOptions& base, const std::string& name, double value);

struct Job {
    std::string sweep;
    double value = 0;
    int repeat = 0;
    std::uint64_t seed = 0;  // base seed + repeat
};
// Every (sweep value, repeat), sweep by sweep, value by value, repeat by repeat.
std::vector<Job> make_jobs(const std::vector<Sweep>& sweeps, int repeats, std::uint64_t seed);

struct Record {
    std::vector<std::optional<double>> percent_errors;  // per free parameter (none: a zero truth)
    double mean_percent_error = 0;                      // over the parameters with a percent error
    double final_error = 0;
    std::size_t evaluations = 0;
    double seconds = 0;

    Json to_json() const;                                             // exact: doubles are written to round-trip
    static Record from_json(const Json& j, const std::string& file);  // InputError naming the file
};

// The fitting problem every job of a study shares: the objective and its views (one or several).
struct Problem {
    const fitting::SearchPlan& plan;
    ResidualObjective& objective;
    const ParameterSpace& space;
    std::span<const FitView> views;
    const optim::GaOptions& ga;  // the base settings
    fitting::Init init;
    const std::vector<double>& truth;  // every parameter
};
// Runs one job's fit and compares it with the truth.
Record run_job(const Problem& problem, const Job& job);

// study.csv: a header naming the free parameters, then one row per job.
std::string csv_header(const ParameterSpace& space);
std::string csv_row(const Job& job, const Record& record);

// Mean and sample standard deviation (0 for one value).
double mean(const std::vector<double>& x);
double sample_sd(const std::vector<double>& x);

struct ConfigurationSummary {
    std::string sweep;
    double value = 0;
    std::size_t fits = 0;
    double mean_percent_error = 0, mean_percent_error_sd = 0, final_error_mean = 0, evaluations_mean = 0,
           seconds_mean = 0, seconds_sd = 0;
};
// One summary per configuration: jobs [k R, (k + 1) R) are configuration k's repeats.
std::vector<ConfigurationSummary> summarise(const std::vector<Job>& jobs, const std::vector<Record>& records,
                                            int repeats);
std::string summary_csv(const std::vector<ConfigurationSummary>& rows);

}  // namespace matfit::study
