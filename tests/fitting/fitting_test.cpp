// The fit library (fitting/): the search plan, checkpoints, the options' checks, one fit's summary,
// its progress callback and output folder, and every model of the list walked through the seam.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "matfit/core/error.h"
#include "matfit/fitting/checkpoint.h"
#include "matfit/fitting/fit.h"
#include "matfit/render/material_io.h"
#include "matfit/render/presets.h"
#include "matfit/study/study.h"
#include "test_util.h"

namespace matfit {
namespace {

using fitting::FitOptions;
using fitting::Global;

Scene small_sphere(int size = 40) { return testing::two_light_sphere(size); }

const PhongMaterial kPhongTruth{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12};

}  // namespace

TEST(SearchPlan, AutoIsEachModelsDefaultWithThePapersBudget) {
    const fitting::SearchPlan phong = fitting::plan_search("auto", ParameterSpace::phong(), 0);
    EXPECT_EQ(phong.name, "varpro+bobyqa");
    EXPECT_EQ(phong.global, Global::varpro);
    EXPECT_EQ(phong.max_evaluations, 2000u);
    EXPECT_TRUE(phong.automatic);
    const fitting::SearchPlan dipole = fitting::plan_search("auto", ParameterSpace::dipole(), 500);
    EXPECT_EQ(dipole.name, "ga+bobyqa");
    EXPECT_EQ(dipole.max_evaluations, 500u);
    // Two thirds of a budget to the global stage before a local one (integer division), all without.
    EXPECT_EQ(dipole.global_budget(2000), 1333u);
    EXPECT_EQ(fitting::plan_search("cmaes", ParameterSpace::phong(), 0).global_budget(2000), 2000u);
    // A requested method without a budget: each stage's own default.
    EXPECT_EQ(fitting::plan_search("ga", ParameterSpace::phong(), 0).max_evaluations, 0u);
    const fitting::SearchPlan local = fitting::plan_search("nelder-mead", ParameterSpace::phong(), 0);
    EXPECT_EQ(local.global, Global::none);
    EXPECT_EQ(local.local, optim::LocalMethod::nelder_mead);
}

TEST(SearchPlan, VarproFallsBackWhenAutomaticAndIsRefusedWhenAskedFor) {
    ParameterSpace lambertian = ParameterSpace::phong();
    lambertian.fix("ks=0");
    const fitting::SearchPlan plan = fitting::plan_search("auto", lambertian, 0);
    EXPECT_EQ(plan.name, "ga+bobyqa");
    EXPECT_EQ(plan.global, Global::ga);
    EXPECT_NE(testing::message_of<InputError>([&] {
                  fitting::plan_search("varpro", lambertian, 0);
              }).find("--optimizer: varpro solves the linear parameters"),
              std::string::npos);
    EXPECT_THROW(fitting::plan_search("varpro", ParameterSpace::dipole(), 0), InputError);
}

TEST(SearchPlan, UnknownOrMisorderedMethodsAreInputErrors) {
    for (const char* bad : {"gaa", "bobyqa+ga", "ga+cmaes", "ga+", "+bobyqa"})
        EXPECT_NE(testing::message_of<InputError>([&] {
                      fitting::plan_search(bad, ParameterSpace::phong(), 0);
                  }).find(std::string("--optimizer: '") + bad + "'"),
                  std::string::npos)
            << bad;
}

TEST(Checkpoint, RoundTripsEveryNumberBitForBit) {
    const auto dir = testing::temp_dir();
    fitting::Checkpoint c;
    c.args = {"fit", "scene.json", "--seed", "3"};
    c.cwd = "/somewhere";
    optim::GaState g;
    g.generation = 7;
    g.evaluations = 225;
    g.seconds = 1.0 / 3.0;
    g.genes = {{0.1, std::nextafter(0.2, 1.0), -3e-300}, {1e300, 0.0, -0.0}};
    g.errors = {1.0 / 7.0, std::numeric_limits<double>::infinity()};
    g.history.push_back(
        {.generation = 0, .evaluations = 1, .best_error = 0.25, .mean_error = 0.5, .best = {0.3}, .seconds = 0.01});
    c.ga = g;
    c.trace.push_back({.evaluation = 4, .seconds = 0.125, .error = 2.0 / 3.0, .x = {0.7, 5e-324}});
    c.trace_evaluations = 225;
    c.trace_seconds = 1.5;
    fitting::write_checkpoint(dir.string(), c);
    const fitting::Checkpoint r = fitting::read_checkpoint(dir.string());
    EXPECT_EQ(r.args, c.args);
    EXPECT_EQ(r.cwd, c.cwd);
    EXPECT_FALSE(r.finished);
    ASSERT_TRUE(r.ga);
    EXPECT_EQ(r.ga->generation, 7);
    EXPECT_EQ(r.ga->evaluations, 225u);
    EXPECT_EQ(r.ga->seconds, g.seconds);
    EXPECT_EQ(r.ga->genes, g.genes);
    EXPECT_TRUE(std::signbit(r.ga->genes[1][2]));
    EXPECT_EQ(r.ga->errors, g.errors);
    ASSERT_EQ(r.ga->history.size(), 1u);
    EXPECT_EQ(r.ga->history[0].best, g.history[0].best);
    ASSERT_EQ(r.trace.size(), 1u);
    EXPECT_EQ(r.trace[0].x, c.trace[0].x);
    EXPECT_EQ(r.trace[0].error, c.trace[0].error);
    EXPECT_EQ(r.trace_seconds, 1.5);
}

TEST(Checkpoint, AnotherVersionOrADamagedFileIsRefusedNamingTheField) {
    const auto dir = testing::temp_dir();
    const std::string file = (dir / fitting::kCheckpointFile).string();
    EXPECT_NE(testing::message_of<InputError>([&] {
                  fitting::read_checkpoint(dir.string());
              }).find("not found: nothing to resume"),
              std::string::npos);
    testing::write_file(file, R"({"matfit_checkpoint": 99, "args": [], "cwd": "/", "finished": false, "trace": {}})");
    EXPECT_NE(testing::message_of<InputError>([&] {
                  fitting::read_checkpoint(dir.string());
              }).find("checkpoint.json: matfit_checkpoint: expected version 1"),
              std::string::npos);
    testing::write_file(file, R"({"matfit_checkpoint": 1, "args": [], "cwd": "/", "finished": false,
        "trace": {"evaluations": 3, "seconds": "0x1p+0", "improvements": [{"evaluation": 1, "seconds": "zz", "error": "0x1p+0", "x": []}]}})");
    EXPECT_NE(testing::message_of<InputError>([&] {
                  fitting::read_checkpoint(dir.string());
              }).find("trace.improvements[0].seconds: 'zz' is not a number"),
              std::string::npos);
    testing::write_file(
        file, R"({"matfit_checkpoint": 1, "args": [], "cwd": "/", "finished": false, "trace": {"evaluations": -1}})");
    EXPECT_NE(testing::message_of<InputError>([&] {
                  fitting::read_checkpoint(dir.string());
              }).find("trace.evaluations: expected a count"),
              std::string::npos);
}

TEST(FitOptions, DefaultsAreValidAndEachCheckNamesTheFlagAndValue) {
    EXPECT_EQ(FitOptions{}.validate(), "");
    FitOptions o;
    o.render.samples_per_pixel = 0;
    EXPECT_EQ(o.validate(), "spp: 0: expected at least 1 sample per pixel");
    o = {};
    o.pixel_noise = 2;
    EXPECT_EQ(o.validate(), "pixel-noise: 2: expected a standard deviation in [0, 1] (display units)");
    o = {};
    o.ga.population = 1;
    EXPECT_EQ(o.validate(), "population: 1: expected at least 2 individuals");
    o = {};
    o.progress_every = -1;
    EXPECT_EQ(o.validate(), "progress-every: -1: expected >= 0 (0 = never)");
    o = {};
    o.render.dipole.max_spacing_mm = 0;
    EXPECT_EQ(o.validate(), "max-spacing: 0: expected a point spacing > 0 (mm)");
    o = {};
    o.resume = true;
    EXPECT_EQ(o.validate(), "resume: expected an output folder to resume");
    o = {};
    o.fixes = {"kd=0.5", "ks=0.5", "b_deg=10"};
    EXPECT_NE(testing::message_of<InputError>([&] { fitting::check_options(o); }).find("every parameter is fixed"),
              std::string::npos);
}

TEST(PercentError, OneRuleAndNoneForAZeroTruth) {
    EXPECT_NEAR(*fitting::percent_error(1.1, 1.0), 10.0, 1e-12);
    EXPECT_NEAR(*fitting::percent_error(-0.9, -1.0), 10.0, 1e-12);
    EXPECT_EQ(*fitting::percent_error(3.0, 4.0), 25.0);
    EXPECT_FALSE(fitting::percent_error(0.1, 0.0));
}

TEST(Fit, ReportsEachGenerationAndEndsWithASummary) {
    const Scene s = small_sphere();
    const RayScene rays(s);
    const Target target{"t.exr", render(s, rays, kPhongTruth), false};
    FitOptions o;
    o.optimizer = "ga";
    o.ga.generations = 5;
    o.ga.population = 8;
    std::vector<int> seen;
    const fitting::FitSummary r =
        fitting::fit({.scene = s, .target = target, .scene_file = "sphere", .truth = kPhongTruth}, o,
                     [&](const fitting::Progress& p) {
                         if (p.event == fitting::Progress::Event::generation) seen.push_back(p.generation);
                         return true;
                     });
    EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3, 4, 5}));
    EXPECT_EQ(r.termination, fitting::Termination::generations);
    EXPECT_EQ(r.generations, 5);
    // The initial population is 8 copies of the Table 2 start (one evaluation), then each
    // generation replaces 80% of 8, rounded down: 6.
    EXPECT_EQ(r.evaluations, 1u + 5u * 6u);
    EXPECT_EQ(r.history.size(), 6u);
    EXPECT_EQ(r.truth.size(), 5u);
    const Json j = r.to_json();
    EXPECT_EQ(j["stop_reason"], "generations");
    EXPECT_EQ(j["evaluations"], r.evaluations);
    EXPECT_EQ(j["model"], "phong");
    EXPECT_NE(r.brief_report().find("image error"), std::string::npos);
    const std::string csv = r.history_csv();
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);  // the header, then generations 0 to 5
}

// Plastic's default plan, variable projection then BOBYQA, on a render of the reference renderer
// (not the fit path's cache) under ambient light, with the ambient fitted: every parameter back
// within 0.5%, and the ambient reported like the material's parameters.
TEST(Fit, PlasticVarproRecoversTheMaterialAndTheAmbientLight) {
    Scene s = small_sphere(48);
    s.shapes.push_back(Sphere{{1.1, 0.9, 0.6}, 0.35});  // occludes part of the sky, casts a shadow
    s.ambient = Rgb(0.08, 0.06, 0.05);
    const RayScene rays(s);
    const PlasticMaterial truth{.kd = {0.55, 0.3, 0.15}, .alpha = 0.12, .eta = 1.6, .ks = 0.8};
    const Target target{"t.exr", render(s, rays, truth), false};
    Scene dark = s;
    dark.ambient = Rgb();  // the fit does not see the scene's ambient: it fits its own
    FitOptions o;
    o.model = PlasticMaterial{};
    o.fit_ambient = true;
    const fitting::FitSummary r = fitting::fit({.scene = dark, .target = target, .scene_file = "sphere", .truth = truth}, o);
    EXPECT_EQ(r.plan.name, "varpro+bobyqa");
    const std::vector<double> want = {0.55, 0.3, 0.15, 0.12, 1.6, 0.8, 0.08, 0.06, 0.05};
    ASSERT_EQ(r.best.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i)
        EXPECT_NEAR(r.best[i], want[i], 5e-3 * want[i]) << r.space.parameters()[i].name;
    EXPECT_TRUE(r.to_json()["parameters"].contains("ambient_g"));
    EXPECT_LT(r.final_error, 1e-8);
}

// A local stage that stops short (a loose step tolerance, from the Table 2 start) leaves its
// budget unused; the profile intervals' refits then meet a lower error, and the fit polishes from
// that point (fitting/fit.cpp): the result is no worse than what the profiles met, its reported
// error is the polished one, and the uncertainty is recomputed there.
TEST(Fit, PolishesFromTheBetterPointItsProfilesMet) {
    Scene s = small_sphere(32);
    const RayScene rays(s);
    const PlasticMaterial truth{.kd = {0.55, 0.3, 0.15}, .alpha = 0.12, .eta = 1.6, .ks = 0.8};
    const Target target{"t.exr", render(s, rays, truth), false};
    FitOptions o;
    o.model = PlasticMaterial{};
    o.optimizer = "bobyqa";
    o.local_tolerance = 0.05;
    const fitting::FitSummary r = fitting::fit({.scene = s, .target = target, .scene_file = "sphere"}, o);
    ASSERT_TRUE(r.polish.has_value());
    ASSERT_TRUE(r.profile_polish.has_value());
    const fitting::ProfilePolish& p = *r.profile_polish;
    EXPECT_EQ(p.start_error, r.polish->best_error);  // where the search's local stage ended
    EXPECT_LT(p.profile_error, p.start_error * (1 - 1e-3));
    EXPECT_LE(r.final_error, p.profile_error);
    EXPECT_EQ(r.final_error, p.final_error);
    EXPECT_EQ(r.evaluations, r.polish->evaluations + p.evaluations);
    ASSERT_TRUE(r.intervals.has_value());
    EXPECT_GE(r.intervals->lowest_error, r.final_error * (1 - 1e-3));  // redone about the result

    // The same search with the default tolerance ends at the minimum itself.
    o.local_tolerance = FitOptions{}.local_tolerance;
    const fitting::FitSummary tight = fitting::fit({.scene = s, .target = target, .scene_file = "sphere"}, o);
    ASSERT_TRUE(tight.polish.has_value());
    EXPECT_LT(tight.polish->best_error, 1e-8);
}

// The translucent model under ambient light: the absorption and the ambient radiance from a render
// of a sphere in a room that also lights its far side (eta, g and the scattering fixed: one image
// does not pin the medium's scale, issue 17).
TEST(Fit, DipoleRecoversTheAbsorptionAndTheAmbientLight) {
    Scene s;
    s.camera.eye = {0, 0, 80};
    s.camera.fov_y_deg = 35;
    s.camera.width = s.camera.height = 32;
    s.shapes.push_back(Sphere{{0, 0, 0}, 20});
    s.lights.push_back(PointLight{{60, 40, 60}, Rgb(6000, 6000, 6000)});
    s.ambient = Rgb(0.12, 0.08, 0.05);
    const RayScene rays(s);
    DipoleMaterial truth;
    truth.eta = 1.3;
    truth.sigma_s = Rgb(2, 1.5, 1);
    truth.sigma_a = Rgb(0.01, 0.02, 0.05);
    truth.single = truth.specular = false;
    RenderOptions ro;
    ro.dipole.spacing_mm = 2.0;
    const Target target{"t.exr", render(s, rays, truth, ro), false};
    Scene dark = s;
    dark.ambient = Rgb();
    FitOptions o;
    o.model = truth;
    o.render.dipole.spacing_mm = 2.0;
    o.fit_ambient = true;
    o.fixes = {"eta=1.3", "g=0", "sigma_s_r=2", "sigma_s_g=1.5", "sigma_s_b=1"};
    const fitting::FitSummary r = fitting::fit({.scene = dark, .target = target, .scene_file = "sphere", .truth = truth}, o);
    std::printf("%s: %zu evaluations, error %g\n", r.plan.name.c_str(), r.evaluations, r.final_error);
    const std::vector<double> want = {0.01, 0.02, 0.05, 0.12, 0.08, 0.05};
    const std::vector<std::string> names = {"sigma_a_r", "sigma_a_g", "sigma_a_b", "ambient_r", "ambient_g", "ambient_b"};
    for (std::size_t i = 0; i < want.size(); ++i) {
        const double got = r.best[static_cast<std::size_t>(r.space.index_of(names[i]))];
        EXPECT_NEAR(got, want[i], 1e-3 * want[i]) << names[i];  // the target is the reference renderer's
    }
}

// Several views with --fit-exposure: one exposure per view ("exposure", "exposure_2"), recovered
// with the material from two renders of one Phong sphere under different lights and exposures
// (ks known: with it unknown kd, ks and the exposures trade, docs/models.md); result.json's views
// and the objective's weights as fit/objective.h states them.
TEST(Fit, SeveralViewsOneExposureEach) {
    const Scene a = small_sphere(40);
    Scene b = a;
    b.lights = {PointLight{{-3, 2, 3}, Rgb(12, 12, 12)}};
    const RayScene ra(a), rb(b);
    Image ia = render(a, ra, kPhongTruth), ib = render(b, rb, kPhongTruth);
    for (float& v : ib.pixels) v *= 1.7f;
    const Target ta{"a.exr", ia, false}, tb{"b.exr", ib, false};
    FitOptions o;
    o.fit_exposure = true;
    o.fixes = {"ks=0.4"};
    o.profile = false;
    fitting::FitInputs in{.scene = a, .target = ta, .scene_file = "a"};
    in.more_views.push_back({.scene = &b, .target = &tb, .scene_file = "b"});
    const fitting::FitSummary r = fitting::fit(in, o);
    ASSERT_EQ(r.views.size(), 2u);
    const std::vector<std::pair<std::string, double>> want = {
        {"kd_r", 0.6}, {"kd_g", 0.3}, {"kd_b", 0.2}, {"b_deg", 12}, {"exposure", 1.0}, {"exposure_2", 1.7}};
    for (const auto& [name, value] : want) {
        const int i = r.space.index_of(name);
        ASSERT_GE(i, 0) << name;
        EXPECT_NEAR(r.best[static_cast<std::size_t>(i)], value, 0.01 * value) << name;
    }
    // The weights: w_v = mean(s) / (V s_v), so w_a s_a = w_b s_b and sum_v w_v s_v = mean(s).
    const ShadingCache ca(a, ra, visible_pixels(a, ra), PhongMaterial{}), cb(b, rb, visible_pixels(b, rb), PhongMaterial{});
    const double sa = ImageObjective(ca, r.space, ta).signal(), sb = ImageObjective(cb, r.space, tb).signal();
    EXPECT_NEAR(r.views[0].weight, 0.5 * (sa + sb) / (2 * sa), 1e-12);
    EXPECT_NEAR(r.views[1].weight, 0.5 * (sa + sb) / (2 * sb), 1e-12);
    EXPECT_NEAR(r.final_error, r.views[0].weight * r.views[0].error + r.views[1].weight * r.views[1].error,
                1e-12 + 1e-9 * r.final_error);
    const Json j = r.to_json();
    ASSERT_EQ(j["views"].size(), 2u);
    EXPECT_EQ(j["views"][1]["scene"], "b");
}

TEST(Fit, TheCallbacksFalseStopsTheFitWithTheBestSoFar) {
    const Scene s = small_sphere();
    const RayScene rays(s);
    const Target target{"t.exr", render(s, rays, kPhongTruth), false};
    for (const char* optimizer : {"ga", "cmaes", "bobyqa"}) {
        FitOptions o;
        o.optimizer = optimizer;
        o.ga.generations = 20;
        o.max_evaluations = 400;
        int calls = 0;
        const fitting::FitSummary r = fitting::fit(
            {.scene = s, .target = target, .scene_file = "sphere"}, o,
            [&](const fitting::Progress& p) { return p.event == fitting::Progress::Event::stage || ++calls < 3; });
        EXPECT_EQ(r.termination, fitting::Termination::interrupted) << optimizer;
        EXPECT_TRUE(std::isfinite(r.final_error)) << optimizer;
        EXPECT_LT(r.evaluations, 400u) << optimizer;
    }
}

TEST(Fit, WritesItsFolderAndRefusesToOverwriteAFit) {
    const auto dir = testing::temp_dir();
    const Scene s = small_sphere();
    const RayScene rays(s);
    const Target target{"t.exr", render(s, rays, kPhongTruth), false};
    FitOptions o;
    o.optimizer = "ga";
    o.ga.generations = 3;
    o.output_dir = (dir / "out").string();
    const fitting::FitInputs in{.scene = s, .target = target, .scene_file = "sphere"};
    const fitting::FitSummary r = fitting::fit(in, o);
    for (const char* f : {"material.json", "result.json", "history.csv", "trace.csv", "best.png", "gen_000.png",
                          "gen_003.png", "checkpoint.json"})
        EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
    EXPECT_TRUE(fitting::read_checkpoint(o.output_dir).finished);
    EXPECT_EQ(material_to_json(load_material((dir / "out" / "material.json").string())), material_to_json(r.material));
    EXPECT_NE(testing::message_of<InputError>([&] { fitting::fit(in, o); }).find("holds a fit already"),
              std::string::npos);
    o.overwrite = true;
    EXPECT_EQ(fitting::fit(in, o).best, r.best);  // deterministic
}

// Every model of the list through the seam: material file round trip, parameter vector round
// trip, reference render, the fit's cache against it, a fit, the error of a known material
// (compare), a study job and the presets. A model missing a hook does not compile; one whose hooks
// disagree with each other fails here.
TEST(Models, EveryModelWalksThroughRenderFitCompareStudyAndPresets) {
    std::vector<std::string> walked;
    for_each_model([&]<class M>(std::type_identity<M>) {
        using Traits = ModelTraits<M>;
        SCOPED_TRACE(Traits::name);
        walked.push_back(Traits::name);
        const Material truth = M{};
        EXPECT_EQ(model_name(truth), std::string(Traits::name));
        EXPECT_EQ(default_material(Traits::name)->index(), truth.index());
        // Material files.
        const Material back = parse_material(material_to_json(truth), "m.json");
        EXPECT_EQ(material_to_json(back), material_to_json(truth));
        // Parameters: the names are unique, each default value valid, and the vector round-trips.
        ParameterSpace space = ParameterSpace::for_material(truth);
        const std::vector<double> x = space.from_material(truth);
        ASSERT_EQ(x.size(), Traits::parameters().size());
        for (std::size_t i = 0; i < x.size(); ++i) {
            EXPECT_TRUE(space.parameters()[i].valid.contains(x[i])) << space.parameters()[i].name;
            EXPECT_EQ(space.index_of(space.parameters()[i].name), static_cast<int>(i));
        }
        EXPECT_EQ(space.from_material(space.to_material(x)), x);
        // Reference render and the fit's cache.
        const Scene s = small_sphere(32);
        const RayScene rays(s);
        const Image img = render(s, rays, truth);
        double sum = 0;
        for (float v : img.pixels) sum += v;
        EXPECT_GT(sum, 0);
        RenderOptions options;
        space.configure(options);
        const std::vector<std::uint32_t> px = visible_pixels(s, rays);
        const ShadingCache cache(s, rays, px, truth, options);
        EXPECT_EQ(cache.model(), std::string(Traits::name));
        const Target target{"t.exr", img, false};
        const ImageObjective objective(cache, space, target);
        EXPECT_LT(objective.error(truth), 1e-4);  // the cache reproduces the reference render
        // A fit, and the error of a known material (compare).
        FitOptions o;
        o.model = truth;
        o.optimizer = "ga";
        o.ga.population = 6;
        o.ga.generations = 2;
        const fitting::FitSummary r =
            fitting::fit({.scene = s, .target = target, .scene_file = "sphere", .truth = truth}, o);
        EXPECT_EQ(r.space.model(), std::string(Traits::name));
        EXPECT_TRUE(std::isfinite(r.final_error));
        ParameterSpace known = ParameterSpace::for_material(r.material);
        known.fix_all(r.material);
        EXPECT_TRUE(known.free_indices().empty());
        // A study job.
        const fitting::SearchPlan plan = fitting::plan_search("ga", space, 0);
        ImageObjective study_objective(cache, space, target);
        const FitView view{&cache, &target, 1.0};
        const study::Record rec = study::run_job({plan, study_objective, space, std::span<const FitView>(&view, 1), o.ga,
                                                  fitting::Init::paper, x},
                                                 {"none", 0, 0, 1});
        EXPECT_EQ(rec.percent_errors.size(), space.free_indices().size());
        // Presets: a model that has them parses each one.
        if constexpr (Traits::has_presets) {
            for (const auto& p : jensen2001_presets())
                EXPECT_EQ(parse_material(Json{{"preset", p.name}}, "p.json").index(), truth.index()) << p.name;
        }
    });
    EXPECT_EQ(walked, model_names());
}

}  // namespace matfit
