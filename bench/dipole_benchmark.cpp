// Per-candidate cost of the translucent fit on the translucent bunny at 256x256 (three point
// lights): the fit's path (DipoleCache + fused Y'CbCr error) against the baseline of rendering
// each candidate with the reference renderer (Jensen-Buhler octree + single-scattering rays),
// measured in the same process; one generation two ways, set-up and a whole fit.
#include <vector>

#include "bench_util.h"
#include "matfit/core/parallel.h"

namespace {

using namespace matfit;

DipoleMaterial table3_marble() {
    DipoleMaterial m;
    m.eta = 1.5;
    m.g = 0.5;
    m.sigma_s = {2.19, 2.62, 3.0};
    m.sigma_a = {0.0021, 0.0041, 0.0071};
    m.highlight_angle_deg = 20;
    return m;
}

bench::FitFixture& fixture() {
    // The candidate is the paper's Table 2 start: eta 1.3, g 0, sigma 1 per mm, b 10 deg.
    static bench::FitFixture f("bunny/translucent.json", 256, table3_marble(), DipoleMaterial{},
                               ParameterSpace::dipole());
    return f;
}

// One generation's 32 descendants (the paper's 0.8 x 40), the same 32 materials both ways: the
// GA evaluates them in parallel, one candidate per worker; the methods that evaluate one candidate
// at a time (CMA-ES, DE, the local ones) spread each candidate's pixels over the workers.
std::vector<Material> generation_materials() {
    std::vector<Material> out;
    for (int i = 0; i < 32; ++i) {
        DipoleMaterial m = table3_marble();
        m.eta = 1.2 + 0.01 * i;
        m.sigma_a = m.sigma_a * (1.0 + 0.05 * i);
        out.push_back(m);
    }
    return out;
}

void BM_DipoleGeneration_IndividualsParallel(benchmark::State& state) {
    bench::FitFixture& f = fixture();
    const auto mats = generation_materials();
    std::vector<double> err(mats.size());
    f.objective.set_parallel_pixels(false);
    for (auto _ : state) {
        parallel_for(mats.size(), [&](std::size_t i) { err[i] = f.objective.error(mats[i]); });
        benchmark::DoNotOptimize(err.data());
    }
}

// What the GA does: ImageObjective::evaluate on the generation, the pixel blocks in parallel and
// each block shaded for all 32 candidates while its tables are in cache.
void BM_DipoleGeneration_Batched(benchmark::State& state) {
    bench::FitFixture& f = fixture();
    std::vector<std::vector<double>> xs;
    for (const auto& m : generation_materials()) xs.push_back(f.space.from_material(m));
    MATFIT_CHECK_EQ(xs.front().size(), f.space.free_indices().size());  // nothing fixed: full = free
    std::vector<double> err(xs.size());
    for (auto _ : state) {
        f.objective.evaluate(xs, err);
        benchmark::DoNotOptimize(err.data());
    }
}

void BM_DipoleGeneration_PixelsParallel(benchmark::State& state) {
    bench::FitFixture& f = fixture();
    const auto mats = generation_materials();
    std::vector<double> err(mats.size());
    f.objective.set_parallel_pixels(true);
    for (auto _ : state) {
        for (std::size_t i = 0; i < mats.size(); ++i) err[i] = f.objective.error(mats[i]);
        benchmark::DoNotOptimize(err.data());
    }
    f.objective.set_parallel_pixels(false);
}

void BM_DipoleCandidate_ReferenceRender(benchmark::State& s) { bench::reference_candidate(s, fixture()); }
void BM_DipoleCandidate_Cached(benchmark::State& s) { bench::cached_candidate(s, fixture()); }
void BM_DipoleSetup(benchmark::State& s) { bench::setup(s, fixture()); }
void BM_DipoleFit_PaperSettings(benchmark::State& s) { bench::paper_fit(s, fixture()); }

}  // namespace

BENCHMARK(BM_DipoleCandidate_ReferenceRender)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleCandidate_Cached)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DipoleGeneration_IndividualsParallel)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleGeneration_PixelsParallel)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleGeneration_Batched)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleSetup)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleFit_PaperSettings)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1)->Repetitions(1);
BENCHMARK_MAIN();
