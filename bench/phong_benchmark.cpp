// Per-candidate cost of the Phong fit on the demo bunny at 512x512 (two point lights):
// the fit's path (ShadingCache + fused Y'CbCr error) against the baseline of rendering every
// candidate with the reference renderer and then comparing, measured in the same process.
#include <benchmark/benchmark.h>

#include "matfit/fit/objective.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"
#include "bench_util.h"

#ifndef MATFIT_SCENES_DIR
#define MATFIT_SCENES_DIR "scenes"
#endif

namespace {

using namespace matfit;
using bench::at_size;

struct Fixture {
    Scene scene = at_size(load_scene(std::string(MATFIT_SCENES_DIR) + "/bunny/scene.json"), 512);
    RayScene rays{scene};
    PhongMaterial truth{.kd = {0.7, 0.4, 0.2}, .ks = 0.3, .highlight_angle_deg = 15};
    PhongMaterial candidate{.kd = {0.5, 0.5, 0.5}, .ks = 0.5, .highlight_angle_deg = 10};
    Target target{"bunny.exr", render(scene, rays, truth), false};
    std::vector<std::uint32_t> pixels = visible_pixels(scene, rays);
    ShadingCache cache{scene, rays, pixels, truth};
    ParameterSpace space = ParameterSpace::phong();
    ImageObjective objective{cache, space, target};
};

Fixture& fixture() {
    static Fixture f;
    return f;
}

void BM_PhongCandidate_ReferenceRender(benchmark::State& state) {
    Fixture& f = fixture();
    for (auto _ : state)
        benchmark::DoNotOptimize(bench::reference_error(f.scene, f.rays, f.candidate, f.target, f.pixels));
    state.counters["pixels"] = static_cast<double>(f.pixels.size());
}

void BM_PhongCandidate_Cached(benchmark::State& state) {
    Fixture& f = fixture();
    for (auto _ : state) benchmark::DoNotOptimize(f.objective.error(f.candidate));
    state.counters["pixels"] = static_cast<double>(f.pixels.size());
}

void BM_PhongSetup(benchmark::State& state) {
    Fixture& f = fixture();
    for (auto _ : state) {
        ShadingCache cache(f.scene, f.rays, f.pixels, f.truth);
        benchmark::DoNotOptimize(cache.size());
    }
}

void BM_PhongFit_PaperSettings(benchmark::State& state) {
    Fixture& f = fixture();
    for (auto _ : state) benchmark::DoNotOptimize(bench::paper_fit(f.scene, f.rays, f.pixels, f.truth, f.space, f.target));
}

}  // namespace

BENCHMARK(BM_PhongCandidate_ReferenceRender)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhongCandidate_Cached)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhongSetup)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhongFit_PaperSettings)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
