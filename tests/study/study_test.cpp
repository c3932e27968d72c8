// The study module: sweeps, jobs, records and their statistics (independent hand computations).
#include <gtest/gtest.h>

#include <cmath>

#include "matfit/core/error.h"
#include "matfit/study/study.h"
#include "test_util.h"

namespace matfit {

TEST(StudySweep, ParsesValuesAndRefusesWhatTheGaWouldRefuse) {
    const optim::GaOptions base;
    const study::Sweep s = study::parse_sweep("mutation=0.1,0.5", base);
    EXPECT_EQ(s.name, "mutation");
    EXPECT_EQ(s.values, (std::vector<double>{0.1, 0.5}));
    EXPECT_EQ(study::swept(base, "population", 12.0).population, 12);
    EXPECT_EQ(testing::message_of<InputError>([&] { study::parse_sweep("mutaton=0.1", base); }),
              "--sweep: unknown GA parameter 'mutaton' (expected replacement, crossover, mutation, mutation-range, "
              "population "
              "or generations); did you mean 'mutation'?");
    EXPECT_EQ(testing::message_of<InputError>([&] { study::parse_sweep("population=10.5", base); }),
              "--sweep: population: 10.5: expected a whole number");
    EXPECT_EQ(testing::message_of<InputError>([&] { study::parse_sweep("crossover=1.5", base); }),
              "--sweep: crossover: 1.5: expected a probability in [0, 1]");
    EXPECT_EQ(testing::message_of<InputError>([&] { study::parse_sweep("crossover=x", base); }),
              "--sweep: crossover: 'x' is not a number");
}

TEST(StudyJobs, ConfigurationByConfigurationWithCommonSeeds) {
    const std::vector<study::Sweep> sweeps = {{"population", {8, 16}}, {"mutation", {0.3}}};
    const std::vector<study::Job> jobs = study::make_jobs(sweeps, 2, 10);
    ASSERT_EQ(jobs.size(), 6u);
    EXPECT_EQ(jobs[0].sweep, "population");
    EXPECT_EQ(jobs[1].seed, 11u);
    EXPECT_EQ(jobs[2].value, 16);
    EXPECT_EQ(jobs[2].seed, 10u);  // every configuration sees the same seeds
    EXPECT_EQ(jobs[5].sweep, "mutation");
    EXPECT_EQ(jobs[5].repeat, 1);
}

TEST(StudyRecord, RoundTripsExactlyThroughJson) {
    study::Record r;
    r.percent_errors = {1.0 / 3.0, std::nullopt, 7e-310};
    r.mean_percent_error = 2.0 / 3.0;
    r.final_error = 1e-9 / 7.0;
    r.evaluations = 1601;
    r.seconds = 0.1;
    const study::Record back = study::Record::from_json(Json::parse(r.to_json().dump()), "c.json");
    EXPECT_EQ(back.percent_errors, r.percent_errors);
    EXPECT_EQ(back.mean_percent_error, r.mean_percent_error);
    EXPECT_EQ(back.final_error, r.final_error);
    EXPECT_EQ(back.evaluations, r.evaluations);
    EXPECT_EQ(back.seconds, r.seconds);
    EXPECT_NE(testing::message_of<InputError>([] {
                  study::Record::from_json(Json{{"percent_errors", Json::array()}}, "c.json");
              }).find("c.json: record.mean_percent_error: missing required field"),
              std::string::npos);
    // A row: a zero truth's column is empty.
    EXPECT_EQ(study::csv_row({"population", 8, 1, 12}, r),
              "population,8,1,12,0.333333,,7e-310,0.666667,1.42857e-10,1601,0.1\n");
}

TEST(StudyStatistics, MeanAndSampleStandardDeviationByHand) {
    EXPECT_DOUBLE_EQ(study::mean({1, 2, 3, 4}), 2.5);
    EXPECT_DOUBLE_EQ(study::sample_sd({1, 2, 3, 4}), std::sqrt(5.0 / 3.0));  // (2.25 + 0.25 + 0.25 + 2.25) / 3
    EXPECT_EQ(study::sample_sd({5}), 0.0);
    std::vector<study::Job> jobs = study::make_jobs({{"crossover", {0.2, 0.8}}}, 2, 1);
    std::vector<study::Record> recs(4);
    for (int i = 0; i < 4; ++i) {
        recs[i].mean_percent_error = i;
        recs[i].evaluations = 10 * (i + 1);
        recs[i].seconds = 1;
    }
    const auto rows = study::summarise(jobs, recs, 2);
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[1].value, 0.8);
    EXPECT_DOUBLE_EQ(rows[1].mean_percent_error, 2.5);
    EXPECT_DOUBLE_EQ(rows[1].mean_percent_error_sd, std::sqrt(0.5));
    EXPECT_DOUBLE_EQ(rows[0].evaluations_mean, 15);
    EXPECT_EQ(rows[0].seconds_sd, 0.0);
    EXPECT_EQ(study::summary_csv(rows).substr(0, 6), "sweep,");
}

}  // namespace matfit
