// Sub-commands of the matfit CLI. Each only wires the libraries together; every error is an
// exception that main() turns into one line and an exit code.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "matfit/optim/ga.h"

namespace matfit {
struct Scene;
struct RenderOptions;
}

namespace matfit::app {

// Accuracy settings of the translucent model (Jensen-Buhler hierarchy, single scattering).
struct DipoleArgs {
    double max_solid_angle = 0.02;  // steradians
    double max_spacing_mm = 1.0;
    int single_samples = 16;        // reference renderer only
    double max_cache_mib = 8192;    // fit only: limit on the fit path's tables
};
// Checks the values (InputError naming the flag) and copies them into `options`.
void apply_dipole_args(const DipoleArgs& args, RenderOptions& options);
// Warns once per open mesh (boundary edges) when the translucent model will render it.
void warn_open_meshes(const Scene& scene);
// Warns once per normal map with masked pixels left out (normals facing away from the camera).
void warn_normal_maps(const Scene& scene);

struct RenderArgs {
    std::string scene, material, output;
    int spp = 1;
    int png_bits = 8;
    int threads = 0;
    DipoleArgs dipole;
};
int run_render(const RenderArgs& args);

// A number for the CSV outputs (history, trace, study): %.6g.
inline std::string fmt(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

// Runs tools/SCRIPT DIR with Debian's /usr/bin/python3 (or $MATFIT_PYTHON); InputError naming
// `flag` if it fails (the plotting tools need python3-matplotlib).
void run_tool(const std::string& flag, const std::string& script, const std::string& dir);

struct FitArgs {
    std::string scene, target, model = "phong", outdir, truth, mask;
    std::string init = "paper";          // paper (Table 2) or random
    std::vector<std::string> fixes;      // NAME=VALUE
    std::string components;              // dipole: comma-separated subset of multiple,single,specular
    std::string entry_transmission;      // dipole: fresnel (default) or diffuse
    DipoleArgs dipole;
    optim::GaOptions ga;
    std::string optimizer = "auto";      // auto, ga, cmaes, de, varpro, bobyqa, nelder-mead, GLOBAL+LOCAL
    std::size_t max_evaluations = 0;     // all stages together; 0: the GA's generations, then 1000 local
    int spp = 1;
    int threads = 0;
    int progress_every = 10;             // write gen_NNN.png every this many generations (0 = never)
    bool quiet = false;                  // no per-generation progress on stderr
    double pixel_noise = -1;             // uncertainty: noise floor per display channel (< 0: 8-bit quantisation)
    bool strip = false;                  // then tools/strip.py: strip.png (the paper's Figure 2)
    std::string target_encoding;         // integer targets: srgb (default) or linear
    bool keep_clipped = false;           // include the target's clipped pixels in the objective
    bool fit_exposure = false;           // search a global radiance scale too (parameter "exposure")
    bool force = false;                  // overwrite an OUTDIR that holds a fit
    bool resume = false;                 // continue the fit OUTDIR's checkpoint.json describes
    std::vector<std::string> argv;       // the arguments after "fit", kept in the checkpoint
};

// What a fit found, for callers that report on it (the demo's Table 3).
struct FitOutcome {
    std::vector<std::string> names;                 // every parameter of the model
    std::vector<bool> searched;                     // false: fixed or unused
    std::vector<std::vector<double>> best;          // the GA's best after each generation (index = generation)
    std::vector<double> final;                      // the result (after a local stage, if any)
    std::vector<double> truth;                      // with --truth
};

// Runs the fit, writes OUTDIR, prints the summary table; returns the exit code.
int run_fit(const FitArgs& args, FitOutcome* outcome = nullptr);

struct StudyArgs {
    std::string scene, truth, target, model, outdir;
    std::vector<std::string> sweeps;     // NAME=v1,v2,...
    int repeats = 3;
    std::vector<std::string> fixes;
    DipoleArgs dipole;
    optim::GaOptions ga;
    std::string optimizer = "ga";        // a study is of the GA by default
    std::string init = "paper";
    std::size_t max_evaluations = 0;
    int threads = 0;
    bool plot = false;                   // then tools/plot_study.py: figure1.png and .svg
    bool resume = false;                 // skip the fits OUTDIR's study-checkpoint.json holds
    bool force = false;                  // overwrite an OUTDIR that holds a study
    std::vector<std::string> argv;       // the settings, kept in the checkpoint (resumable_args)
};
// Runs the sweeps, writes OUTDIR/study.csv and summary.csv; returns the exit code.
int run_study(const StudyArgs& args);

struct ImportArgs {
    std::string folder, image, output;
};
// Writes a scene for one photograph of a DiLiGenT-style folder; returns the exit code.
int run_import_diligent(const ImportArgs& args);

struct CompareArgs {
    std::string scene, target, material, outdir, target_encoding;
    bool keep_clipped = false;
    int threads = 0;
    DipoleArgs dipole;
};
// Prints the objective's error of a material against a photograph; with an outdir also the
// render, the target and their difference.
int run_compare(const CompareArgs& args);

struct DemoArgs {
    std::string outdir = "demo-out";
    std::string model = "phong";
    std::uint64_t seed = 1;
    int threads = 0;
};
int run_demo(const DemoArgs& args);

}  // namespace matfit::app
