// Per-candidate cost of the translucent fit on the translucent bunny at 256x256 (three point
// lights): the fit's path (DipoleCache + fused Y'CbCr error) against the baseline of rendering
// each candidate with the reference renderer (Jensen-Buhler octree + single-scattering rays),
// measured in the same process.
#include <benchmark/benchmark.h>

#include <memory>

#include "matfit/fit/objective.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"
#include "bench_util.h"
#include "matfit/core/parallel.h"
#include "matfit/render/dipole_cache.h"

#ifndef MATFIT_SCENES_DIR
#define MATFIT_SCENES_DIR "scenes"
#endif

namespace {

using namespace matfit;
using bench::at_size;

DipoleMaterial table3_marble() {
    DipoleMaterial m;
    m.eta = 1.5;
    m.g = 0.5;
    m.sigma_s = {2.19, 2.62, 3.0};
    m.sigma_a = {0.0021, 0.0041, 0.0071};
    m.highlight_angle_deg = 20;
    return m;
}

struct Fixture {
    Scene scene = at_size(load_scene(std::string(MATFIT_SCENES_DIR) + "/bunny/translucent.json"), 256);
    RayScene rays{scene};
    DipoleMaterial truth = table3_marble();
    DipoleMaterial candidate = DipoleMaterial{};  // Table 2: eta 1.3, g 0, sigma 1, b 10
    Target target{"bunny.exr", render(scene, rays, truth), false};
    std::vector<std::uint32_t> pixels = visible_pixels(scene, rays);
    ShadingCache cache{scene, rays, pixels, truth};
    ParameterSpace space = ParameterSpace::dipole();
    ImageObjective objective{cache, space, target};
    std::unique_ptr<DipoleCache> dipole_cache =
        std::make_unique<DipoleCache>(scene, rays, pixels, 1, DipoleOptions{}, DipoleCacheOptions{});
};

Fixture& fixture() {
    static Fixture f;
    return f;
}

void BM_DipoleCandidate_ReferenceRender(benchmark::State& state) {
    Fixture& f = fixture();
    for (auto _ : state)
        benchmark::DoNotOptimize(bench::reference_error(f.scene, f.rays, f.candidate, f.target, f.pixels));
    state.counters["pixels"] = static_cast<double>(f.pixels.size());
}

void BM_DipoleCandidate_Cached(benchmark::State& state) {
    Fixture& f = fixture();
    for (auto _ : state) benchmark::DoNotOptimize(f.objective.error(f.candidate));
    state.counters["pixels"] = static_cast<double>(f.pixels.size());
    state.counters["cache_MiB"] = static_cast<double>(f.cache.dipole_bytes()) / (1 << 20);
}

void BM_DipoleSetup(benchmark::State& state) {
    Fixture& f = fixture();
    for (auto _ : state) {
        ShadingCache cache(f.scene, f.rays, f.pixels, f.truth);
        benchmark::DoNotOptimize(cache.size());
    }
}

// One generation's 32 descendants (the paper's 0.8 x 40): the fit evaluates them in parallel, one
// candidate per worker (IndividualsParallel); the alternative keeps candidates in turn and splits
// each one's pixels over the workers (PixelsParallel). The same 32 materials for both.
std::vector<DipoleMaterial> generation_materials() {
    std::vector<DipoleMaterial> out;
    for (int i = 0; i < 32; ++i) {
        DipoleMaterial m = table3_marble();
        m.eta = 1.2 + 0.01 * i;
        m.sigma_a = m.sigma_a * (1.0 + 0.05 * i);
        out.push_back(m);
    }
    return out;
}

void BM_DipoleGeneration_IndividualsParallel(benchmark::State& state) {
    Fixture& f = fixture();
    const auto mats = generation_materials();
    std::vector<double> err(mats.size());
    for (auto _ : state) {
        parallel_for(mats.size(), [&](std::size_t i) { err[i] = f.objective.error(mats[i]); });
        benchmark::DoNotOptimize(err.data());
    }
}

void BM_DipoleGeneration_PixelsParallel(benchmark::State& state) {
    Fixture& f = fixture();
    const auto mats = generation_materials();
    const DipoleCache& dc = *f.dipole_cache;
    const std::size_t n = dc.pixel_count(), blocks = (n + 255) / 256;
    std::vector<Rgb> rad(n);
    for (auto _ : state) {
        for (const auto& m : mats) {
            const auto pc = dc.prepare(m);
            parallel_for(blocks, [&](std::size_t b) {
                const std::size_t begin = b * 256, len = std::min<std::size_t>(256, n - begin);
                dc.shade(m, *pc, begin, std::span<Rgb>(rad.data() + begin, len));
            });
            benchmark::DoNotOptimize(rad.data());
        }
    }
}

void BM_DipoleFit_PaperSettings(benchmark::State& state) {
    Fixture& f = fixture();
    for (auto _ : state) benchmark::DoNotOptimize(bench::paper_fit(f.scene, f.rays, f.pixels, f.truth, f.space, f.target));
}

}  // namespace

BENCHMARK(BM_DipoleCandidate_ReferenceRender)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleCandidate_Cached)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DipoleGeneration_IndividualsParallel)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleGeneration_PixelsParallel)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleSetup)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleFit_PaperSettings)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1)->Repetitions(1);
BENCHMARK_MAIN();
