// Running one fit (Ceres' Solver::Solve, in our terms): a scene and a target photograph (or
// several views, each a scene and a target, of one material) and options in; a FitSummary out, and optionally the output folder (material.json, result.json,
// history.csv, trace.csv, best.png, gen_NNN.png, checkpoint.json; docs/cli.md). The CLI, the demo,
// the study and the tests call this; the CLI only parses flags into FitOptions and prints.
//
// One fit's path: per view the objective's pixels (visible, inside the mask, not clipped) and the
// shading cache of the model (render/); the views' combined image objective (fit/objective.h), the
// search plan (plan.h, search.h), for the translucent model a polish on finer tables when the
// found medium asks for them, the noise-only uncertainty at the optimum (fit/uncertainty.h), the
// profile intervals (fit/intervals.h), the outputs.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "matfit/fit/intervals.h"
#include "matfit/fit/objective.h"
#include "matfit/fit/parameter_space.h"
#include "matfit/fit/uncertainty.h"
#include "matfit/fitting/plan.h"
#include "matfit/fitting/search.h"
#include "matfit/optim/ga.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene.h"

namespace matfit::fitting {

// Every field defaulted: FitOptions{} is the paper's GA settings with the default ("auto") search.
struct FitOptions {
    // What is fitted.
    Material model = PhongMaterial{};  // the model, and its settings that are not parameters (the dipole's components)
    std::vector<std::string> fixes;    // "NAME=VALUE": parameters held at a value ("kd=0.5" holds kd_r, kd_g, kd_b)
    bool fit_exposure = false;         // also search a global radiance scale, parameter "exposure" in [0.05, 20]
    bool fit_ambient = false;          // also search a uniform ambient light's RGB radiance (docs/models.md)

    // How it is searched.
    std::string optimizer = "auto";   // auto, ga, cmaes, de, varpro, bobyqa, nelder-mead, or GLOBAL+LOCAL (plan.h)
    std::size_t max_evaluations = 0;  // all stages together; 0: "auto" 2,000, else each stage's default
    Init init = Init::paper;          // the GA's (and a lone local method's) start
    double local_tolerance = 1e-5;    // the local stage stops when a step moves every coordinate by less
                                      // than this fraction of its box width, in (0, 1) (NLopt's xtol)
    optim::GaOptions ga;  // the paper's GA settings (population 40, 50 generations, 0.8, 0.8, 0.8, 30%), seed

    // The objective.
    bool keep_clipped = false;  // keep the target's clipped pixels (>= 99% of full scale) in the error
    RenderOptions render;       // samples per pixel; the translucent model's accuracy and memory limit
    int threads = 0;            // worker threads (0: all cores); results never depend on it

    // The uncertainty.
    double pixel_noise =
        -1;  // the smallest pixel noise to assume, per display channel in [0, 1]; < 0: 8-bit quantisation
    bool profile = true;        // profile-likelihood intervals (fit/intervals.h) after the search
    double model_error = 0.02;  // the relative model-data difference the intervals assume, [0, 0.5]

    // The output folder (all optional).
    std::string output_dir;   // empty: nothing is written
    int progress_every = 10;  // with output_dir: gen_NNN.png every this many GA generations (0: never)
    bool resume = false;      // continue the fit output_dir's checkpoint.json describes
    bool overwrite = false;   // replace an output_dir that holds a fit (else refused)
    std::vector<std::string>
        settings;  // kept in the checkpoint as given: what the caller needs to resume (the CLI: its arguments)

    // "" when valid, else "name: value: what is expected", the name as the CLI spells the flag
    // ("spp", "pixel-noise", "population", ...).
    std::string validate() const;
};

// Why the search ended.
enum class Termination {
    generations,   // the GA ran its generations
    target_error,  // the GA reached the target error
    time_limit,    // the GA's time limit
    evaluations,   // the budget of evaluations (CMA-ES, DE, varpro; the GA's share)
    skipped,       // no global stage (a lone local method)
    interrupted,   // a signal, or the progress callback's false: the best so far
};
// As result.json writes it ("generations", "target_error", ...).
const char* termination_name(Termination t);

// The polish on finer translucent tables (fit.cpp, "refinement").
struct Refinement {
    double spacing_mm = 0, setup_seconds = 0;
    std::size_t evaluations = 0;
    double start_error = 0, final_error = 0;
    std::string stop_reason;
};

// The polish from the profiles' lowest point, when their refits met a better one than the search's
// end (fit.cpp; result.json "optimizer"."profile_polish").
struct ProfilePolish {
    double start_error = 0;    // the search's end
    double profile_error = 0;  // the profiles' lowest, where the polish started
    std::size_t evaluations = 0;
    double final_error = 0;
    std::string stop_reason;
};

// What a fit reports per view (result.json "views").
struct ViewSummary {
    std::string scene_file, target_file, mask_file;
    std::size_t pixels = 0, clipped_pixels = 0;
    double weight = 1;        // in the combined objective
    double error = 0;         // the view's own error at the result
    std::size_t cache_bytes = 0;  // its fit tables (memory per view)
};

struct FitSummary {
    ParameterSpace space = ParameterSpace::phong();  // the model's parameters, fixed and unused ones marked
    std::vector<double> best;                        // every parameter, physical units
    Material material;                               // the fitted material (what material.json holds)
    double final_error = 0;                          // the objective at `best` (on the refined tables if refined)
    std::size_t evaluations = 0;                     // all stages
    int generations = 0;                             // GA generations after the initial one
    Termination termination = Termination::generations;
    double seconds = 0, setup_seconds = 0;
    std::size_t pixels = 0, clipped_pixels = 0;  // in the objective; of the object's, clipped by the target
    std::size_t cache_bytes = 0;                 // the larger of the fit's precomputed tables (translucent)
    double peak_rss_mib = 0;
    SearchPlan plan;
    int evolution_runs = 0;  // CMA-ES / DE runs (restarts + 1)
    std::optional<optim::LocalResult> polish;
    std::optional<Refinement> refinement;
    std::optional<ProfilePolish> profile_polish;
    UncertaintyReport uncertainty;               // noise only (linearised)
    std::optional<IntervalReport> intervals;     // profile likelihood (options.profile)
    std::vector<optim::GaGeneration> history;          // the GA's generations (best: free vector)
    std::vector<optim::TracedObjective::Entry> trace;  // every improvement (x: free vector)
    std::vector<double> truth;                         // with a truth: every parameter
    std::vector<std::string> warnings;                 // also reported as they happen (Progress::Event::warning)

    std::vector<ViewSummary> views;  // one per view (a single view too)

    // What the run was given, for result.json.
    FitOptions options;
    std::string scene_file, target_file, mask_file;
    bool target_ldr = true, target_encoded = true;

    bool interrupted() const { return termination == Termination::interrupted; }
    // result.json (docs/cli.md).
    Json to_json() const;
    // The table `matfit fit` prints: each parameter, its truth and error; the error, evaluations,
    // time; the parameters the image barely constrains.
    std::string brief_report() const;
    // history.csv (one row per GA generation: the paper's Table 3) and trace.csv (every improvement).
    std::string history_csv() const;
    std::string trace_csv() const;
};

// A view of a multi-view fit besides the first (issue 17): another scene (camera, lights) and its
// target, of the same material.
struct FitViewInput {
    const Scene* scene = nullptr;
    const Target* target = nullptr;
    std::string scene_file;
    std::vector<std::uint8_t> mask;
    std::string mask_file;
    std::optional<bool> keep_clipped;  // else FitOptions::keep_clipped
};

struct FitInputs {
    const Scene& scene;
    const Target& target;
    std::string scene_file;          // for messages and result.json
    std::vector<std::uint8_t> mask;  // empty, or the camera's size: nonzero pixels are in the objective
    std::string mask_file;
    std::optional<Material> truth;  // then percent errors per parameter
    std::optional<bool> keep_clipped;  // the first view's, else FitOptions::keep_clipped
    // More views of the same material: the objective combines them (MultiViewObjective,
    // fit/objective.h); the first view is scene/target above.
    std::vector<FitViewInput> more_views;
};


// Runs the fit. Throws InputError for invalid options or inputs (before any rendering where it
// can) and for an output_dir that holds a fit without resume or overwrite. `progress` returning
// false, or `stop` set (from a signal handler), stops it: then termination is interrupted and
// everything is written with the best so far.
FitSummary fit(const FitInputs& inputs, const FitOptions& options, const ProgressCallback& progress = {},
               const std::atomic<bool>* stop = nullptr);
// The checks fit() makes of the options before any work (validate(), the fixes, the plan), for
// callers that want to refuse bad options before loading a scene. Throws InputError.
void check_options(const FitOptions& options);

// The model (and its settings) that a model name, the dipole's comma-separated components
// ("multiple,single,specular") and its entry transmission ("fresnel", "diffuse") name; "" for the
// defaults. InputError naming the CLI's flag.
Material fit_model(const std::string& model, const std::string& components = "", const std::string& entry = "");
// "paper" or "random".
Init parse_init(const std::string& init);

// One percent-error rule for every report (fit, study, demo): 100 |fit - truth| / |truth|, and
// none for a zero truth (then the absolute error is reported instead, and means leave it out).
std::optional<double> percent_error(double fit, double truth);

}  // namespace matfit::fitting
