// Shared by the benchmarks: one fit's fixed inputs (scene, target rendered from a truth, the
// cache and objective), the naive baseline, and the benchmark bodies both models run.
#pragma once

#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "matfit/core/parallel.h"
#include "matfit/fit/objective.h"
#include "matfit/optim/ga.h"
#include "matfit/render/renderer.h"
#include "matfit/scene/scene_io.h"

#ifndef MATFIT_SCENES_DIR
#define MATFIT_SCENES_DIR "scenes"
#endif

namespace matfit::bench {

// The scene with its camera resized (the benchmarks' image sizes).
inline Scene at_size(Scene s, int size) {
    s.camera.width = s.camera.height = size;
    return s;
}

struct FitFixture {
    FitFixture(const std::string& scene_file, int size, const Material& truth_, const Material& candidate_,
               ParameterSpace space_)
        : scene(at_size(load_scene(std::string(MATFIT_SCENES_DIR) + "/" + scene_file), size)),
          rays(scene),
          truth(truth_),
          candidate(candidate_),
          target{scene_file, render(scene, rays, truth), false},
          pixels(visible_pixels(scene, rays)),
          cache(scene, rays, pixels, truth),
          space(std::move(space_)),
          objective(cache, space, target) {}

    Scene scene;
    RayScene rays;
    Material truth, candidate;
    Target target;
    std::vector<std::uint32_t> pixels;
    ShadingCache cache;
    ParameterSpace space;
    ImageObjective objective;
};

// The baseline a fit would pay without its cache: render the candidate with the reference
// renderer, then compare it with the target.
inline void reference_candidate(benchmark::State& state, FitFixture& f) {
    for (auto _ : state) {
        const Image img = render(f.scene, f.rays, f.candidate);
        double sum = 0;
        for (std::uint32_t p : f.pixels)
            sum += squared_distance(to_ycbcr(encode_for_comparison(img.at(p), false)),
                                    to_ycbcr(srgb_encode(f.target.image.at(p))));
        benchmark::DoNotOptimize(sum);
    }
    state.counters["pixels"] = static_cast<double>(f.pixels.size());
}

// The fit's path: the cache and the fused error, one thread.
inline void cached_candidate(benchmark::State& state, FitFixture& f) {
    for (auto _ : state) benchmark::DoNotOptimize(f.objective.error(f.candidate));
    state.counters["pixels"] = static_cast<double>(f.pixels.size());
    if (const std::size_t b = f.cache.bytes()) state.counters["cache_MiB"] = static_cast<double>(b) / (1 << 20);
}

// A streaming read of `v` (eight independent sums, so that the adds do not bound it): what a pass
// over that many bytes costs at the memory bandwidth the data's cache level gives.
inline float streaming_sum(const std::vector<float>& v) {
    float lane[16] = {};
    std::size_t i = 0;
    for (; i + 16 <= v.size(); i += 16)
        for (int j = 0; j < 16; ++j) lane[j] += v[i + j];
    for (; i < v.size(); ++i) lane[0] += v[i];
    float sum = 0;
    for (float x : lane) sum += x;
    return sum;
}

// a() then b() in every iteration, each timed on its own, so that both see the same machine state
// (this machine's load moves 10-20% between runs): their mean seconds an iteration.
template <class A, class B>
std::pair<double, double> time_alternately(benchmark::State& state, A&& a, B&& b) {
    double a_s = 0, b_s = 0;
    for (auto _ : state) {
        const auto t0 = std::chrono::steady_clock::now();
        a();
        const auto t1 = std::chrono::steady_clock::now();
        b();
        const auto t2 = std::chrono::steady_clock::now();
        a_s += std::chrono::duration<double>(t1 - t0).count();
        b_s += std::chrono::duration<double>(t2 - t1).count();
    }
    const double n = static_cast<double>(state.iterations());
    return {a_s / n, b_s / n};
}

// The one-time set-up of the cache.
inline void setup(benchmark::State& state, FitFixture& f) {
    for (auto _ : state) {
        const ShadingCache cache(f.scene, f.rays, f.pixels, f.truth);
        benchmark::DoNotOptimize(cache.size());
    }
}

// A fixed workload that is none of matfit's code, timed in the same process as a bound's
// benchmark so that the figure can be read against the machine's speed at the time (this VM's
// speed drifts by 10% within a session: docs/performance-history.md, session 23): three passes over 128
// MiB of floats, each element read, a square root and a few multiply-adds, written back, on every
// core (parallel_for). Seconds.
inline double machine_reference_seconds() {
    constexpr std::size_t kChunk = std::size_t{1} << 16;
    static std::vector<float> values(std::size_t{1} << 25, 1.0f);
    std::vector<float> sums(values.size() / kChunk, 0.0f);
    const auto t0 = std::chrono::steady_clock::now();
    for (int pass = 0; pass < 3; ++pass)
        parallel_for(sums.size(), [&](std::size_t c) {
            float s = 0;
            for (std::size_t k = c * kChunk; k < (c + 1) * kChunk; ++k) {
                const float x = values[k] * 1.0001f + 0.5f;
                s += std::sqrt(x) * x;
                values[k] = x * 0.5f;
            }
            sums[c] += s;
        });
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(sums.data());
    return std::chrono::duration<double>(t1 - t0).count();
}

// A whole fit with the paper's settings (40 individuals, 50 generations, probabilities 0.8,
// Table 2 start), set-up included; the individuals of a generation run in parallel. Counters: the
// machine's reference workload just before each fit (reference_ms) and the fit's time over it
// (fit_over_reference), which moves with the code but not with the machine's speed of the day.
inline void paper_fit(benchmark::State& state, FitFixture& f) {
    double reference = 0, fit = 0;
    for (auto _ : state) {
        state.PauseTiming();  // not part of the fit's figure
        reference += machine_reference_seconds();
        state.ResumeTiming();
        const auto t0 = std::chrono::steady_clock::now();
        const ShadingCache cache(f.scene, f.rays, f.pixels, f.truth);
        const ImageObjective objective(cache, f.space, f.target);
        benchmark::DoNotOptimize(
            optim::run_ga(objective, f.space.free_bounds(), f.space.free_paper_initial(), {}).best_error);
        fit += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    state.counters["reference_ms"] = 1e3 * reference / static_cast<double>(state.iterations());
    state.counters["fit_over_reference"] = fit / reference;
}

}  // namespace matfit::bench
