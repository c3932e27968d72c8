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
// The memory-bandwidth limit of a candidate: a streaming read of as many bytes as it reads (the
// cache's terms and the target's Y'CbCr; the shaded block stays in L1), timed alternately with
// the candidate itself in each iteration, so that both see the same machine state. Counters:
// read_ms, candidate_ms and their ratio (the issue: within 2x of the limit).
void BM_PhongCandidate_VsStreamingRead(benchmark::State& state) {
    bench::FitFixture& f = fixture();
    const std::size_t bytes = f.cache.bytes() + f.pixels.size() * sizeof(YCbCr);
    std::vector<float> buffer(bytes / sizeof(float), 1.0f);
    const auto [read_s, candidate_s] = bench::time_alternately(
        state, [&] { benchmark::DoNotOptimize(bench::streaming_sum(buffer)); },
        [&] { benchmark::DoNotOptimize(f.objective.error(f.candidate)); });
    state.counters["MB"] = static_cast<double>(bytes) / 1e6;
    state.counters["read_ms"] = 1e3 * read_s;
    state.counters["candidate_ms"] = 1e3 * candidate_s;
    state.counters["ratio"] = candidate_s / read_s;
    state.counters["GB_per_s"] = static_cast<double>(bytes) / read_s / 1e9;
}
void BM_PhongSetup(benchmark::State& s) { bench::setup(s, fixture()); }
void BM_PhongFit_PaperSettings(benchmark::State& s) { bench::paper_fit(s, fixture()); }

}  // namespace

BENCHMARK(BM_PhongCandidate_ReferenceRender)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhongCandidate_Cached)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhongCandidate_VsStreamingRead)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhongSetup)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PhongFit_PaperSettings)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
