// matfit: single-image appearance acquisition (Munoz et al.). This file only parses the command
// line and turns errors into one line and an exit code: 2 for bad input, 1 for internal errors.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>

#include "commands.h"
#include "matfit/core/error.h"
#include "matfit/fitting/report.h"
#include "matfit/render/presets.h"
#include "matfit/render/renderer.h"
#include "resume.h"

using namespace matfit;

namespace {

void add_ga_options(CLI::App* cmd, optim::GaOptions& ga) {
    cmd->add_option("--population", ga.population, "individuals per generation")->capture_default_str();
    cmd->add_option("--generations", ga.generations, "generations after the initial one")->capture_default_str();
    cmd->add_option("--replacement", ga.replacement, "fraction replaced each generation, in [0, 1]")
        ->capture_default_str();
    cmd->add_option("--crossover", ga.crossover, "crossover probability, in [0, 1]")->capture_default_str();
    cmd->add_option("--mutation", ga.mutation, "per-gene mutation probability, in [0, 1]")->capture_default_str();
    cmd->add_option("--mutation-range", ga.mutation_range, "largest relative change of a mutated gene")
        ->capture_default_str();
    cmd->add_option("--target-error", ga.target_error, "stop once the image error is at most this (0 = off)")
        ->capture_default_str();
    cmd->add_option("--time-limit", ga.time_limit_s, "stop after this many seconds (0 = off)")->capture_default_str();
    cmd->add_option("--seed", ga.seed, "random seed")->capture_default_str();
}

// The translucent model's accuracy flags, bound to the library's options (their defaults).
void add_dipole_options(CLI::App* cmd, RenderOptions& o) {
    cmd->add_option("--max-solid-angle", o.dipole.max_solid_angle,
                    "translucent: use an octree node whole below this solid angle, sr (0 = brute force)")
        ->capture_default_str();
    cmd->add_option("--max-spacing", o.dipole.max_spacing_mm, "translucent: largest irradiance point spacing, mm")
        ->capture_default_str();
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "matfit: measure a material from one photograph or several (Phong, plastic or the Jensen dipole BSSRDF; "
        "the paper's genetic algorithm and other optimisers)"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "matfit 0.1.0");

    app::RenderArgs render;
    auto* rc = app.add_subcommand("render", "render a scene with a material (reference renderer)");
    rc->add_option("scene", render.scene, "scene JSON file")->required();
    rc->add_option("--material", render.material, "material JSON file, or inline JSON")->required();
    rc->add_option("-o,--output", render.output, "output image (.exr, .pfm: linear; .png: sRGB)")->required();
    rc->add_option("--spp", render.options.samples_per_pixel, "samples per pixel")
        ->capture_default_str()
        ->check(CLI::Range(1, 4096));
    rc->add_option("--png-bits", render.png_bits, "PNG bit depth (8 or 16)")
        ->capture_default_str()
        ->check(CLI::IsMember({8, 16}));
    rc->add_option("--threads", render.threads, "worker threads (0 = all cores)")->capture_default_str();
    rc->add_option("--ambient", render.ambient, "R,G,B: ambient radiance replacing the scene's (a fit's fitted ambient)")
        ->delimiter(',')
        ->expected(3);
    add_dipole_options(rc, render.options);
    rc->add_option("--single-samples", render.options.dipole.single.samples,
                   "translucent: distances per channel of the single-scattering estimate")
        ->capture_default_str();

    app::FitArgs fit;
    auto* fc =
        app.add_subcommand("fit", "fit a material to a target image (the paper's GA, CMA-ES, DE, local methods)");
    fc->add_option("scene", fit.scene, "scene JSON file (or give the views with --view / --capture)");
    fc->add_option("target", fit.target, "target image (.png/.jpg: sRGB LDR; .exr/.pfm/.hdr: linear)");
    fc->add_option("--view", fit.views,
                   "SCENE TARGET: one more view of the same material (repeatable; the flags apply to every view)");
    fc->add_option("--capture", fit.capture,
                   "capture file listing views with per-view settings (docs/cli.md; import-diligent --image writes one)");
    fc->add_option("--model", fit.model, "reflectance model: phong, dipole or plastic")->capture_default_str();
    fc->add_option("--components", fit.components,
                   "dipole: comma-separated subset of multiple,single,specular (default all three)");
    fc->add_option("--entry-transmission", fit.entry_transmission, "dipole: fresnel (default) or diffuse");
    fitting::FitOptions& fo = fit.options;
    add_dipole_options(fc, fo.render);
    fc->add_option("--pixel-noise", fo.pixel_noise,
                   "uncertainty: smallest pixel noise to assume, per display channel in [0, 1] (default: 8-bit "
                   "quantisation, 1/(255 sqrt 12))");
    fc->add_option("--model-error", fo.model_error,
                   "intervals: the relative difference between the model and the data to allow for (renderer, "
                   "calibration), in [0, 0.5]")
        ->capture_default_str();
    fc->add_flag("!--no-profile", fo.profile,
                 "skip the profile-likelihood intervals (result.json then has the noise-only uncertainty alone)");
    fc->add_option("--max-cache-mib", fo.render.dipole_cache.max_mib,
                   "translucent: refuse a fit whose precomputed tables could exceed this, MiB")
        ->capture_default_str();
    fc->add_option("-o,--outdir", fo.output_dir, "output folder")->required();
    fc->add_option(
        "--target-encoding", fit.target_encoding,
        "PNG/JPEG targets: srgb (default: display-encoded) or linear (raw camera values, e.g. 16-bit DiLiGenT)");
    fc->add_flag(
        "--fit-exposure", fo.fit_exposure,
        "also search a global scale of the render (parameter 'exposure', [0.05, 20]) for photos of unknown exposure");
    fc->add_flag("--fit-ambient", fo.fit_ambient,
                 "also search a uniform ambient light's RGB radiance (ambient_r, ambient_g, ambient_b; every model)");
    fc->add_flag("--keep-clipped", fo.keep_clipped,
                 "keep target pixels with a channel >= 99% of full scale in the objective (left out by default)");
    fc->add_option("--truth", fit.truth, "ground-truth material (reports percent error per parameter)");
    fc->add_option("--mask", fit.mask, "image restricting the objective to its bright pixels");
    fc->add_option("--init", fit.init, "initial population: paper (Table 2) or random")->capture_default_str();
    fc->add_option("--fix", fo.fixes, "hold a parameter at a value, NAME=VALUE (repeatable)");
    fc->add_option("--spp", fo.render.samples_per_pixel, "samples per pixel of the candidate renders")
        ->capture_default_str();
    fc->add_option("--threads", fo.threads, "worker threads (0 = all cores)")->capture_default_str();
    fc->add_option("--progress-every", fo.progress_every, "write gen_NNN.png every N generations (0 = never)")
        ->capture_default_str();
    fc->add_flag("-q,--quiet", fit.quiet, "no per-generation progress on stderr");
    fc->add_option("--export", fit.exports,
                   "then export the fitted material and the (first) scene: blender, pbrt-v4, mitsuba3 or mitsuba0.6, "
                   "into OUTDIR/FORMAT (repeatable; docs/export.md)");
    fc->add_flag("--report", fit.report, "then write OUTDIR/report.html: views, convergence, parameters (docs/cli.md)");
    fc->add_flag("--strip", fit.strip,
                 "then lay out the paper's Figure 2: target, best every --progress-every generations, fit (strip.png)");
    fc->add_option("--optimizer", fo.optimizer,
                   "auto (phong, plastic: varpro+bobyqa, dipole: ga+bobyqa; docs/optimizers.md), ga (the paper's), "
                   "cmaes, de (pagmo2), varpro (phong: kd, ks solved linearly, b searched; plastic: kd, ks solved, "
                   "alpha and eta searched), bobyqa, nelder-mead (NLopt, local), "
                   "or GLOBAL+LOCAL such as ga+bobyqa")
        ->capture_default_str();
    fc->add_option("--max-evaluations", fo.max_evaluations,
                   "objective evaluations for all stages together (0: auto 2000; ga its generations, then 1000 local)")
        ->capture_default_str();
    add_ga_options(fc, fo.ga);
    fc->add_flag("--force", fo.overwrite, "overwrite an OUTDIR that holds a fit (result.json or checkpoint.json)");
    fc->add_flag("--resume-internal", fo.resume)->group("");  // set by `fit --resume OUTDIR` (checkpoint.h)
    std::string resume_dir;  // only for --help: main() turns `fit --resume OUTDIR` into the saved command line
    fc->add_option("--resume", resume_dir,
                   "continue the interrupted fit in this OUTDIR: matfit fit --resume OUTDIR [-q]");

    app::ExportArgs exporting;
    auto* ec = app.add_subcommand(
        "export", "write a material (and its scene) for Blender, pbrt-v4, Mitsuba 3 or Mitsuba 0.6 (docs/export.md)");
    ec->add_option("material", exporting.material, "material JSON file (a fit's material.json), or inline JSON")
        ->required();
    ec->add_option("--to", exporting.format, "blender, pbrt-v4, mitsuba3 or mitsuba0.6")->required();
    ec->add_option("--scene", exporting.scene, "also the scene: camera, lights, meshes, render settings");
    ec->add_option("-o,--outdir", exporting.outdir, "output folder")->required();
    ec->add_option("--samples", exporting.samples, "samples per pixel of the exported render settings")
        ->capture_default_str()
        ->check(CLI::Range(1, 1 << 20));
    ec->add_flag("--force", exporting.force, "write into an OUTDIR that is not empty");

    app::StudyArgs study;
    auto* sc = app.add_subcommand(
        "study", "the paper's GA study: sweep GA parameters, several fits each (study.csv, summary.csv)");
    sc->add_option("scene", study.scene, "scene JSON file")->required();
    sc->add_option("--truth", study.truth, "the material the target is rendered from (and the errors are against)")
        ->required();
    sc->add_option("--target", study.target, "a target image instead of rendering the truth");
    sc->add_option("--view", study.views,
                   "SCENE: one more view of the truth (repeatable), its target rendered from the truth; every fit "
                   "uses all the views");
    sc->add_option("--model", study.model, "phong, dipole or plastic (default: the truth's)");
    sc->add_option(
        "--sweep", study.sweeps,
        "NAME=v1,v2,...: replacement, crossover, mutation, mutation-range, population or generations (repeatable)");
    sc->add_option("--repeats", study.repeats, "fits per value, seeds seed, seed + 1, ...")->capture_default_str();
    sc->add_option("--fix", study.fixes, "hold a parameter at a value, NAME=VALUE (repeatable)");
    sc->add_option("--optimizer", study.optimizer, "as for fit (default the paper's GA)")->capture_default_str();
    sc->add_option("--max-evaluations", study.max_evaluations, "as for fit")->capture_default_str();
    sc->add_option("--init", study.init, "paper or random")->capture_default_str();
    sc->add_option("-o,--outdir", study.outdir, "output folder")->required();
    sc->add_option("--threads", study.threads, "worker threads (0 = all cores)")->capture_default_str();
    sc->add_flag("--resume", study.resume,
                 "continue the study in OUTDIR with the same settings: finished fits are not run again");
    sc->add_flag("--force", study.force, "overwrite an OUTDIR that holds a study");
    sc->add_flag("--report", study.report, "then write OUTDIR/report.html: the Figure 1 panels and the table");
    sc->add_flag("--plot", study.plot, "then draw the paper's Figure 1 (figure1.png, .svg; needs python3-matplotlib)");
    add_dipole_options(sc, study.render);
    add_ga_options(sc, study.ga);

    app::DemoArgs demo;
    auto* dc = app.add_subcommand("demo", "render the built-in bunny scene with a known material and fit it back");
    dc->add_option("-o,--outdir", demo.outdir, "output folder")->capture_default_str();
    dc->add_option("--model", demo.model, "phong, dipole or plastic")->capture_default_str();
    dc->add_option("--seed", demo.seed, "random seed")->capture_default_str();
    dc->add_option("--threads", demo.threads, "worker threads (0 = all cores)")->capture_default_str();
    dc->add_flag("!--no-profile", demo.profile, "skip the fit's profile-likelihood intervals");

    app::ImportArgs import;
    auto* ic = app.add_subcommand("import-diligent",
                                  "write a scene for one photograph of a DiLiGenT-style photometric-stereo folder");
    ic->add_option("folder", import.folder,
                   "folder with filenames.txt, light_directions.txt, light_intensities.txt, Normal_gt.png, mask.png")
        ->required();
    ic->add_option("--image", import.image,
                   "the photograph, as named in filenames.txt (052 or 052.png), or a comma-separated list (019,052,091): "
                   "then -o is a capture file, with a scene per photograph beside it")
        ->required();
    ic->add_option("-o,--output", import.output, "scene JSON to write")->required();
    ic->add_option("--shape", import.shape,
                   "normal_map (the folder's normals) or sphere (a spherical object: the exact sphere of the mask's "
                   "silhouette, the mask applied by fit --mask or the capture)")
        ->check(CLI::IsMember({"normal_map", "sphere"}))
        ->capture_default_str();

    app::CompareArgs compare;
    auto* cc = app.add_subcommand(
        "compare", "the fit's error of a material against a photograph (relighting checks), and difference images");
    cc->add_option("scene", compare.scene, "scene JSON file (or give the views with --view / --capture)");
    cc->add_option("target", compare.target, "photograph or render to compare with");
    cc->add_option("--view", compare.views, "SCENE TARGET: one more view (repeatable): each view's error, then the combined");
    cc->add_option("--capture", compare.capture, "capture file listing views (as fit --capture)");
    cc->add_option("--material", compare.material, "material JSON file, or inline JSON")->required();
    cc->add_option("--target-encoding", compare.target_encoding, "PNG/JPEG targets: srgb (default) or linear");
    cc->add_flag("--keep-clipped", compare.keep_clipped, "keep the target's clipped pixels in the error");
    cc->add_option("--mask", compare.mask,
                   "image restricting the error to its bright pixels (as fit's; a capture view's own mask wins)");
    cc->add_option("-o,--outdir", compare.outdir, "also write render.png, target.png, diff.png and compare.json here");
    cc->add_option("--threads", compare.threads, "worker threads (0 = all cores)")->capture_default_str();
    cc->add_option("--ambient", compare.ambient, "R,G,B: ambient radiance replacing the scene's (a fit's fitted ambient)")
        ->delimiter(',')
        ->expected(3);
    cc->add_option("--spp", compare.options.samples_per_pixel,
                   "samples per pixel of the render (an area average, as another renderer's pixel)")
        ->capture_default_str()
        ->check(CLI::Range(1, 4096));
    add_dipole_options(cc, compare.options);

    std::string report_dir;
    auto* rpc = app.add_subcommand("report", "write OUTDIR/report.html for a fit's or a study's folder");
    rpc->add_option("outdir", report_dir, "a fit's or a study's output folder")->required();

    auto* pc = app.add_subcommand("presets", "list the measured translucent materials (Jensen et al. 2001)");

    const std::string first = argc > 1 ? argv[1] : "";
    const auto subcommands = app.get_subcommands([](const CLI::App*) { return true; });
    const bool known = std::any_of(subcommands.begin(), subcommands.end(),
                                   [&](const CLI::App* c) { return c->get_name() == first; });
    if (!first.empty() && first[0] != '-' && !known) {
        std::string names;
        for (std::size_t i = 0; i < subcommands.size(); ++i)
            names += (i == 0 ? "" : i + 1 == subcommands.size() ? " or " : ", ") + subcommands[i]->get_name();
        std::fprintf(stderr, "matfit: error: unknown command '%s' (expected %s; see --help)\n", argv[1], names.c_str());
        return 2;
    }
    // `fit --resume OUTDIR` runs the command line its checkpoint saved.
    app::Resume resume;
    std::vector<char*> resumed_argv;
    try {
        resume = app::resume_command_line(argc, argv);
    } catch (const InputError& e) {
        std::fprintf(stderr, "matfit: error: %s\n", e.what());
        return 2;
    }
    if (resume.finished) return 0;
    if (!resume.command.empty()) {
        for (auto& a : resume.command) resumed_argv.push_back(a.data());
        argc = static_cast<int>(resumed_argv.size());
        argv = resumed_argv.data();
    }
    try {
        app.parse(argc, argv);
        if (*fc) fit.options.settings = app::resumable_args(argc, argv);
        if (*sc) study.argv = app::resumable_args(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "matfit: error: %s (see --help)\n", e.what());
        return 2;
    }

    try {
        if (*pc) {
            std::printf("%-11s %28s %28s\n", "preset", "sigma_s' [1/mm] (R G B)", "sigma_a [1/mm] (R G B)");
            for (const auto& m : jensen2001_presets())
                std::printf("%-11s %8.4g %8.4g %8.4g   %8.4g %8.4g %8.4g\n", m.name, m.sigma_s_prime.r,
                            m.sigma_s_prime.g, m.sigma_s_prime.b, m.sigma_a.r, m.sigma_a.g, m.sigma_a.b);
            std::printf(
                "source: Jensen, Marschner, Levoy, Hanrahan, SIGGRAPH 2001 (via pbrt-v3's table).\n"
                "a preset sets eta = %.1f, g = %.0f (sigma_s = sigma_s'), b_deg = %.0f; any field overrides it:\n"
                "  --material '{\"preset\": \"marble\", \"eta\": 1.5}'\n",
                kPresetEta, kPresetG, kPresetHighlightDeg);
            return 0;
        }
        if (*rc) return app::run_render(render);
        if (*fc) return app::run_fit(fit);
        if (*dc) return app::run_demo(demo);
        if (*sc) return app::run_study(study);
        if (*ic) return app::run_import_diligent(import);
        if (*cc) return app::run_compare(compare);
        if (*ec) return app::run_export(exporting);
        if (*rpc) {
            std::printf("wrote %s\n", fitting::write_report(report_dir).c_str());
            return 0;
        }
    } catch (const InputError& e) {
        std::fprintf(stderr, "matfit: error: %s\n", e.what());
        return 2;
    } catch (const std::filesystem::filesystem_error& e) {
        // A path the user gave that cannot be used (no permission, a name too long, a full disk).
        std::fprintf(stderr, "matfit: error: %s\n", e.what());
        return 2;
    } catch (const optim::InvalidArgument& e) {
        // Settings an optimiser refused (a study's, say): bad input like any other.
        std::fprintf(stderr, "matfit: error: %s\n", e.what());
        return 2;
    } catch (const InternalError& e) {
        std::fprintf(stderr, "matfit: internal error: %s\n", e.what());
        return 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "matfit: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
