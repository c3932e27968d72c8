// Sub-commands of the matfit CLI. Each only wires the libraries together; every error is an
// exception that main() turns into one line and an exit code.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "matfit/export/export.h"
#include "matfit/fitting/capture.h"
#include "matfit/fitting/fit.h"
#include "matfit/optim/ga.h"
#include "matfit/render/renderer.h"

namespace matfit::app {

// Warns once per normal map with masked pixels left out (normals facing away from the camera).
void warn_normal_maps(const Scene& scene);
// Checks the render options (InputError naming the flag).
void check_render_options(const RenderOptions& options);

struct RenderArgs {
    std::string scene, material, output;
    int png_bits = 8;
    int threads = 0;
    std::vector<double> ambient;  // --ambient R,G,B: replaces the scene's ambient radiance
    RenderOptions options;  // --spp and the translucent model's accuracy flags
};
int run_render(const RenderArgs& args);

// Runs tools/SCRIPT DIR with Debian's /usr/bin/python3 (or $MATFIT_PYTHON); InputError naming
// `flag` if it fails (the plotting tools need python3-matplotlib).
void run_tool(const std::string& flag, const std::string& script, const std::string& dir);

// `matfit fit`: the flags, bound straight to the library's options where they are the same.
struct FitArgs {
    std::string scene, target, truth, mask;
    std::vector<std::pair<std::string, std::string>> views;  // --view SCENE TARGET, after the positional view
    std::string capture;                                      // --capture FILE: more views
    std::string model = "phong";
    std::string init = "paper";      // paper (Table 2) or random
    std::string components;          // dipole: comma-separated subset of multiple,single,specular
    std::string entry_transmission;  // dipole: fresnel (default) or diffuse
    std::string target_encoding;     // integer targets: srgb (default) or linear
    bool quiet = false;              // no per-generation progress on stderr
    bool strip = false;              // then tools/strip.py: strip.png (the paper's Figure 2)
    std::vector<std::string> exports;  // --export FORMAT: the fitted material and first scene, OUTDIR/FORMAT/
    bool report = false;             // then OUTDIR/report.html (fitting/report.h)
    fitting::FitOptions options;     // everything else (fitting/fit.h)
};

// Runs the fit, prints the summary table; returns the exit code. `summary`: what the fit found.
int run_fit(const FitArgs& args, fitting::FitSummary* summary = nullptr);
// The views a command was given: the positional SCENE TARGET, then each --view, then the capture
// file's (`mask` for those without their own). InputError for SCENE without TARGET or no view.
std::vector<fitting::CaptureView> collect_views(const std::string& command, const std::string& scene,
                                                const std::string& target,
                                                const std::vector<std::pair<std::string, std::string>>& views,
                                                const std::string& capture, const std::string& mask);

struct StudyArgs {
    std::string scene, truth, target, model, outdir;
    std::vector<std::string> views;  // --view SCENE: more views, their targets rendered from the truth
    std::vector<std::string> sweeps;  // NAME=v1,v2,...
    int repeats = 3;
    std::vector<std::string> fixes;
    RenderOptions render;  // the translucent model's accuracy flags
    optim::GaOptions ga;
    std::string optimizer = "ga";  // a study is of the GA by default
    std::string init = "paper";
    std::size_t max_evaluations = 0;
    int threads = 0;
    bool plot = false;              // then tools/plot_study.py: figure1.png and .svg
    bool report = false;            // then OUTDIR/report.html (fitting/report.h)
    bool resume = false;            // skip the fits OUTDIR's study-checkpoint.json holds
    bool force = false;             // overwrite an OUTDIR that holds a study
    std::vector<std::string> argv;  // the settings, kept in the checkpoint (resumable_args)
};
// Runs the sweeps, writes OUTDIR/study.csv and summary.csv; returns the exit code.
int run_study(const StudyArgs& args);

struct ImportArgs {
    std::string folder, image, output;
    std::string shape = "normal_map";  // or "sphere": the mask's sphere (scene/diligent.h)
};
// Writes a scene for one photograph of a DiLiGenT-style folder; returns the exit code.
int run_import_diligent(const ImportArgs& args);

struct CompareArgs {
    std::string scene, target, material, outdir, target_encoding;
    std::string mask;                                        // --mask: as fit's
    std::vector<std::pair<std::string, std::string>> views;  // --view SCENE TARGET
    std::string capture;                                      // --capture FILE
    bool keep_clipped = false;
    int threads = 0;
    std::vector<double> ambient;  // --ambient R,G,B: replaces the scene's ambient radiance
    RenderOptions options;  // the translucent model's accuracy flags
};
// Replaces the scene's ambient radiance by --ambient's three values (none given: unchanged);
// InputError for negative values.
void apply_ambient(Scene& scene, const std::vector<double>& ambient);
// Prints the objective's error of a material against a photograph; with an outdir also the
// render, the target and their difference.
int run_compare(const CompareArgs& args);

struct ExportArgs {
    std::string material, format, scene, outdir;
    int samples = 256;
    bool force = false;
};
// --to's value as a format (InputError naming `flag` otherwise).
exporting::Format parse_export_format(const std::string& flag, const std::string& name);
// Exports and prints the warnings (stderr) and the files written (stdout).
void export_and_report(const Material& material, exporting::Format format, const Scene* scene,
                       const std::string& outdir, const exporting::ExportOptions& options);
int run_export(const ExportArgs& args);

struct DemoArgs {
    std::string outdir = "demo-out";
    std::string model = "phong";
    std::uint64_t seed = 1;
    int threads = 0;
    bool profile = true;  // the fit's profile intervals (--no-profile skips them)
};
int run_demo(const DemoArgs& args);

}  // namespace matfit::app
