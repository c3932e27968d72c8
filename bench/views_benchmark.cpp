// The cost of several views (issue 17): one generation of 40 candidates evaluated on 1 and on 3
// views of the bunny (the same camera, the lights turned about the vertical axis by 0, 100 and
// -100 degrees), and whole default fits of 1 and 3 views, for the plastic and the translucent
// models, in the same process. The 3-view figures over the 1-view ones are the ratios
// docs/performance.md quotes (the bound: 3.3).
#include <cmath>
#include <memory>

#include "bench_util.h"
#include "matfit/core/rng.h"
#include "matfit/fitting/fit.h"

namespace {

using namespace matfit;

// The scene with its point lights turned by `deg` about the vertical axis through the look-at point.
Scene turned(Scene s, double deg) {
    const double a = deg * kPi / 180, c = std::cos(a), sn = std::sin(a);
    const Vec3 o = s.camera.look_at;
    for (Light& l : s.lights)
        if (auto* p = std::get_if<PointLight>(&l)) {
            const Vec3 d = p->position - o;
            p->position = o + Vec3(c * d.x + sn * d.z, d.y, -sn * d.x + c * d.z);
        }
    return s;
}

struct Views {
    Views(const std::string& scene_file, int size, const Material& truth_, ParameterSpace space_)
        : truth(truth_), space(std::move(space_)) {
        const Scene base = bench::at_size(load_scene(std::string(MATFIT_SCENES_DIR) + "/" + scene_file), size);
        RenderOptions ro;
        space.configure(ro);
        for (double deg : {0.0, 100.0, -100.0}) {
            scenes.push_back(std::make_unique<Scene>(turned(base, deg)));
            rays.push_back(std::make_unique<RayScene>(*scenes.back()));
            targets.push_back(std::make_unique<Target>(Target{scene_file, render(*scenes.back(), *rays.back(), truth), false}));
            caches.push_back(std::make_unique<ShadingCache>(*scenes.back(), *rays.back(),
                                                            visible_pixels(*scenes.back(), *rays.back()), truth, ro));
        }
    }
    MultiViewObjective objective(std::size_t n) const {
        std::vector<const ShadingCache*> c;
        std::vector<const Target*> t;
        for (std::size_t v = 0; v < n; ++v) {
            c.push_back(caches[v].get());
            t.push_back(targets[v].get());
        }
        return MultiViewObjective(c, t, space);
    }
    // A generation: 40 candidates in the search box around the truth.
    std::vector<std::vector<double>> generation() const {
        Rng rng(7, 0, 0, 0);
        const optim::BoxBounds b = space.free_bounds();
        std::vector<std::vector<double>> xs(40);
        for (auto& x : xs)
            for (std::size_t j = 0; j < b.dimension(); ++j) x.push_back(rng.uniform(b.lower[j], b.upper[j]));
        return xs;
    }
    fitting::FitInputs inputs(std::size_t n) const {
        fitting::FitInputs in{.scene = *scenes[0], .target = *targets[0], .scene_file = "bunny"};
        for (std::size_t v = 1; v < n; ++v)
            in.more_views.push_back({.scene = scenes[v].get(), .target = targets[v].get(), .scene_file = "bunny"});
        return in;
    }
    Material truth;
    ParameterSpace space;
    std::vector<std::unique_ptr<Scene>> scenes;
    std::vector<std::unique_ptr<RayScene>> rays;
    std::vector<std::unique_ptr<Target>> targets;
    std::vector<std::unique_ptr<ShadingCache>> caches;
};

const Views& plastic() {
    static const Views v("bunny/scene.json", 256, PlasticMaterial{.kd = {0.6, 0.35, 0.2}, .alpha = 0.08, .eta = 1.5},
                         ParameterSpace::for_material(PlasticMaterial{}));
    return v;
}

const Views& dipole() {
    static const Views v("bunny/translucent.json", 128, DipoleMaterial{.eta = 1.5, .g = 0.5, .sigma_s = {2.19, 2.62, 3.0},
                                                                       .sigma_a = {0.0021, 0.0041, 0.0071}},
                         ParameterSpace::for_material(DipoleMaterial{}));
    return v;
}

void generation(benchmark::State& state, const Views& v) {
    const std::size_t n = static_cast<std::size_t>(state.range(0));
    const MultiViewObjective f = v.objective(n);
    const auto xs = v.generation();
    std::vector<double> out(xs.size());
    for (auto _ : state) {
        f.evaluate(xs, out);
        benchmark::DoNotOptimize(out.data());
    }
    double mib = 0;
    for (std::size_t i = 0; i < n; ++i) mib += static_cast<double>(v.caches[i]->bytes()) / (1 << 20);
    state.counters["views"] = static_cast<double>(n);
    state.counters["cache_MiB"] = mib;
}

void default_fit(benchmark::State& state, const Views& v, const Material& model) {
    const std::size_t n = static_cast<std::size_t>(state.range(0));
    const fitting::FitInputs in = v.inputs(n);
    for (auto _ : state) {
        fitting::FitOptions o;
        o.model = model;
        o.profile = false;  // the search and its set-up; the intervals are their own figure
        benchmark::DoNotOptimize(fitting::fit(in, o).final_error);
    }
    state.counters["views"] = static_cast<double>(n);
}

void BM_PlasticGeneration(benchmark::State& s) { generation(s, plastic()); }
void BM_DipoleGeneration(benchmark::State& s) { generation(s, dipole()); }
void BM_PlasticFit_Default(benchmark::State& s) { default_fit(s, plastic(), PlasticMaterial{}); }
void BM_DipoleFit_Default(benchmark::State& s) { default_fit(s, dipole(), DipoleMaterial{}); }

}  // namespace

BENCHMARK(BM_PlasticGeneration)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleGeneration)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlasticFit_Default)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DipoleFit_Default)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_MAIN();
