// Per-candidate cost of the Phong fit on the demo bunny at 512x512 (two point lights): the fit's
// path (ShadingCache + fused Y'CbCr error) against the baseline of rendering every candidate with
// the reference renderer and then comparing, measured in the same process; set-up and a whole fit.
#include "bench_util.h"

namespace {

using namespace matfit;

bench::FitFixture& fixture() {
    static bench::FitFixture f(
        "bunny/scene.json", 512, PhongMaterial{.kd = {0.7, 0.4, 0.2}, .ks = 0.3, .highlight_angle_deg = 15},
        PhongMaterial{.kd = {0.5, 0.5, 0.5}, .ks = 0.5, .highlight_angle_deg = 10}, ParameterSpace::phong());
    return f;
}

void BM_PhongCandidate_ReferenceRender(benchmark::State& s) { bench::reference_candidate(s, fixture()); }
void BM_PhongCandidate_Cached(benchmark::State& s) { bench::cached_candidate(s, fixture()); }
void BM_PhongSetup(benchmark::State& s) { bench::setup(s, fixture()); }
void BM_PhongFit_PaperSettings(benchmark::State& s) { bench::paper_fit(s, fixture()); }

}  // namespace

BENCHMARK(BM_PhongCandidate_ReferenceRender)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhongCandidate_Cached)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhongSetup)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhongFit_PaperSettings)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
