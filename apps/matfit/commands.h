// Sub-commands of the matfit CLI. Each only wires the libraries together; every error is an
// exception that main() turns into one line and an exit code.
#pragma once

#include <string>
#include <vector>

#include "matfit/optim/ga.h"

namespace matfit::app {

struct RenderArgs {
    std::string scene, material, output;
    int spp = 1;
    int png_bits = 8;
    int threads = 0;
};
int run_render(const RenderArgs& args);

struct FitArgs {
    std::string scene, target, model = "phong", outdir, truth, mask;
    std::string init = "paper";          // paper (Table 2) or random
    std::vector<std::string> fixes;      // NAME=VALUE
    optim::GaOptions ga;
    int spp = 1;
    int threads = 0;
    int progress_every = 10;             // write gen_NNN.png every this many generations (0 = never)
    bool quiet = false;                  // no per-generation progress on stderr
};

// Runs the fit, writes OUTDIR, prints the summary table; returns the exit code.
int run_fit(const FitArgs& args);

struct DemoArgs {
    std::string outdir = "demo-out";
    std::string model = "phong";
    std::uint64_t seed = 1;
    int threads = 0;
};
int run_demo(const DemoArgs& args);

}  // namespace matfit::app
