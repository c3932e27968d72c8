// Per-candidate cost of the plastic fit on the demo bunny at 512x512 (two point lights): the fit's
// path (ShadingCache + fused Y'CbCr error) against rendering every candidate with the reference
// renderer and comparing, in the same process; the coating's tables alone; set-up; whole fits.
#include "bench_util.h"
#include "matfit/fitting/fit.h"
#include "matfit/render/plastic.h"

namespace {

using namespace matfit;

const PlasticMaterial kTruth{.kd = {0.6, 0.35, 0.2}, .alpha = 0.08, .eta = 1.5, .ks = 1};

bench::FitFixture& fixture() {
    static bench::FitFixture f("bunny/scene.json", 512, kTruth,
                               PlasticMaterial{.kd = {0.5, 0.5, 0.5}, .alpha = 0.1, .eta = 1.5, .ks = 1},
                               ParameterSpace::for_material(PlasticMaterial{}));
    return f;
}

void BM_PlasticCandidate_ReferenceRender(benchmark::State& s) { bench::reference_candidate(s, fixture()); }

// Every candidate a new (alpha, eta): its coating's tables are computed (as in a search, where
// the remembered ones rarely come back), then the cached terms are shaded and compared.
void BM_PlasticCandidate_Cached(benchmark::State& s) {
    bench::FitFixture& f = fixture();
    double alpha = 0.1;
    for (auto _ : s) {
        alpha *= 1 + 1e-9;
        PlasticMaterial m = std::get<PlasticMaterial>(f.candidate);
        m.alpha = alpha;
        benchmark::DoNotOptimize(f.objective.error(m));
    }
    s.counters["pixels"] = static_cast<double>(f.pixels.size());
}

// The same candidate again: its coating remembered (a GA child that inherits alpha and eta).
void BM_PlasticCandidate_CachedSameCoating(benchmark::State& s) { bench::cached_candidate(s, fixture()); }

void BM_PlasticCoatingTables(benchmark::State& s) {
    double alpha = 0.1;
    for (auto _ : s) {
        alpha *= 1 + 1e-9;
        benchmark::DoNotOptimize(compute_plastic_coating(alpha, 1.5).internal_reflectance);
    }
}

void BM_PlasticSetup(benchmark::State& s) { bench::setup(s, fixture()); }
void BM_PlasticFit_PaperSettings(benchmark::State& s) { bench::paper_fit(s, fixture()); }

// The default fit (varpro+bobyqa, the 2000-evaluation budget), set-up included, nothing written.
void BM_PlasticFit_Default(benchmark::State& s) {
    bench::FitFixture& f = fixture();
    for (auto _ : s) {
        fitting::FitOptions o;
        o.model = PlasticMaterial{};
        benchmark::DoNotOptimize(fitting::fit({.scene = f.scene, .target = f.target, .scene_file = "bunny"}, o).final_error);
    }
}

}  // namespace

BENCHMARK(BM_PlasticCandidate_ReferenceRender)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlasticCandidate_Cached)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlasticCandidate_CachedSameCoating)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlasticCoatingTables)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlasticSetup)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlasticFit_PaperSettings)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlasticFit_Default)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
