// Per-candidate cost of the plastic fit on the demo bunny at 512x512 (two point lights): the fit's
// path (ShadingCache + fused Y'CbCr error) against rendering every candidate with the reference
// renderer and comparing, in the same process; the coating's tables alone; set-up; whole fits; and
// against Phong on the same scene in the same process (issue 20: "plastic at Phong's speed").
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

// Phong on the same scene and pixels (phong_benchmark.cpp's materials): the baseline.
bench::FitFixture& phong_fixture() {
    static bench::FitFixture f(
        "bunny/scene.json", 512, PhongMaterial{.kd = {0.7, 0.4, 0.2}, .ks = 0.3, .highlight_angle_deg = 15},
        PhongMaterial{.kd = {0.5, 0.5, 0.5}, .ks = 0.5, .highlight_angle_deg = 10}, ParameterSpace::phong());
    return f;
}

// A plastic candidate with a new coating (as BM_PlasticCandidate_Cached) and a Phong candidate,
// timed alternately in each iteration so that both see the same machine state. Counters:
// plastic_ms, phong_ms and their ratio.
void BM_PlasticCandidate_VsPhong(benchmark::State& state) {
    bench::FitFixture& f = fixture();
    bench::FitFixture& g = phong_fixture();
    double alpha = 0.1;
    const auto [plastic_s, phong_s] = bench::time_alternately(
        state,
        [&] {
            alpha *= 1 + 1e-9;  // a new coating each time
            PlasticMaterial m = std::get<PlasticMaterial>(f.candidate);
            m.alpha = alpha;
            benchmark::DoNotOptimize(f.objective.error(m));
        },
        [&] { benchmark::DoNotOptimize(g.objective.error(g.candidate)); });
    state.counters["plastic_ms"] = 1e3 * plastic_s;
    state.counters["phong_ms"] = 1e3 * phong_s;
    state.counters["ratio"] = plastic_s / phong_s;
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

// A new coating's tables: interpolated in the grid (plastic_grid.h) inside the search box; the
// baseline, their quadrature at 24 x 24 nodes, is what a coating outside the box costs (and what
// every coating cost before the grid).
void BM_PlasticCoatingTables(benchmark::State& s) {
    double alpha = 0.1;
    for (auto _ : s) {
        alpha *= 1 + 1e-9;
        benchmark::DoNotOptimize(compute_plastic_coating(alpha, 1.5).internal_reflectance);
    }
}
void BM_PlasticCoatingTables_Quadrature(benchmark::State& s) {
    double alpha = 0.1;
    for (auto _ : s) {
        alpha *= 1 + 1e-9;
        benchmark::DoNotOptimize(integrate_coating<24>(alpha, 1.5).internal_reflectance);
    }
}

void BM_PlasticSetup(benchmark::State& s) { bench::setup(s, fixture()); }
void BM_PlasticFit_PaperSettings(benchmark::State& s) { bench::paper_fit(s, fixture()); }
void BM_PhongFit_PaperSettings_SameScene(benchmark::State& s) { bench::paper_fit(s, phong_fixture()); }

// The default fit (varpro+bobyqa, the 2000-evaluation budget), set-up included, nothing written.
void BM_PlasticFit_Default(benchmark::State& s) {
    bench::FitFixture& f = fixture();
    for (auto _ : s) {
        fitting::FitOptions o;
        o.model = PlasticMaterial{};
        benchmark::DoNotOptimize(
            fitting::fit({.scene = f.scene, .target = f.target, .scene_file = "bunny"}, o).final_error);
    }
}

}  // namespace

BENCHMARK(BM_PlasticCandidate_ReferenceRender)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlasticCandidate_Cached)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlasticCandidate_CachedSameCoating)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlasticCandidate_VsPhong)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlasticCoatingTables)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlasticCoatingTables_Quadrature)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlasticSetup)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlasticFit_PaperSettings)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhongFit_PaperSettings_SameScene)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlasticFit_Default)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
