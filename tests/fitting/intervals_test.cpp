// The profile-likelihood intervals (fit/intervals.h, optim/profile.h): coverage on targets the fit
// path did not make, narrowness on its own exact renders, and the closed forms they rest on.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <mutex>
#include <vector>

#include "matfit/core/parallel.h"
#include "matfit/core/rng.h"
#include "matfit/fitting/fit.h"
#include "matfit/optim/profile.h"
#include "test_util.h"

namespace matfit {
namespace {

// A quadratic bowl f = sum_j (x_j - c_j)^2 / s_j^2 with one valley direction coupled: the profile
// of x_0 is (x_0 - c_0)^2 / (s_0^2 + s_1^2) when x_1 can trade with it, so the interval at a
// threshold t is c_0 +- sqrt(t (s_0^2 + s_1^2)), by hand.
class Bowl final : public optim::Objective {
public:
    double operator()(std::span<const double> x) const override {
        const double u = x[0] - 1 + (x[1] - 2);  // x_0 and x_1 trade one for one (a valley)
        const double v = x[1] - 2;
        return u * u / 0.04 + v * v / 0.09 + (x[2] - 3) * (x[2] - 3) / 0.01;
    }
};

TEST(ProfileIntervals, MatchTheClosedFormOfAQuadraticValley) {
    const Bowl f;
    optim::BoxBounds b{{-10, -10, -10}, {10, 10, 10}, {}};
    optim::ProfileOptions o;
    o.threshold = 1.0;
    const auto iv = optim::profile_intervals(f, b, {1, 2, 3}, 0.0, o);
    // x_0 = 1 + (u - v): its profile minimises u^2/0.04 + v^2/0.09 with u - v = d, = d^2 / 0.13.
    // x_2 alone: 0.1. x_1 = 2 + v with u free: v^2 / 0.09, 0.3.
    const double w[3] = {std::sqrt(0.13), 0.3, 0.1}, c[3] = {1, 2, 3};
    for (int j = 0; j < 3; ++j) {
        ASSERT_TRUE(iv[j].low && iv[j].high) << j;
        // Exact from any bracket: the crossing is interpolated linearly in sqrt(P - f_min).
        EXPECT_NEAR(*iv[j].low, c[j] - w[j], 1e-6 * w[j]) << j;
        EXPECT_NEAR(*iv[j].high, c[j] + w[j], 1e-6 * w[j]) << j;
        std::printf("quadratic valley, x_%d: ends within %.2e and %.2e of the closed form (relative to the half-width)\n",
                    j, std::abs(*iv[j].low - (c[j] - w[j])) / w[j], std::abs(*iv[j].high - (c[j] + w[j])) / w[j]);
    }
    // A bound inside the interval: unbounded on that side.
    b.upper[2] = 3.05;
    const auto cut = optim::profile_intervals(f, b, {1, 2, 3}, 0.0, o);
    EXPECT_FALSE(cut[2].high);
    EXPECT_TRUE(cut[2].low);
    o.threshold = 0;
    EXPECT_THROW(optim::profile_intervals(f, b, {1, 2, 3}, 0.0, o), optim::InvalidArgument);
}

// Profiles that are no quadratic, where sqrt(P - f_min) is not linear in the coordinate and the
// default refinements must close in on the crossing (one dimension, so the profile is the
// function; d = |x - 1|, threshold t = 0.5): P = d^p for p = 1, 3 and 4, crossing at d = t^(1/p),
// and P = d^2 + d^4, quadratic near the optimum and quartic beyond, crossing at d^2 = (sqrt(1 +
// 4t) - 1) / 2 (0.605). Each within 0.1% of the half-width. Three bisections of the first bracket
// [0, 1] with linear interpolation, the method before session 19, miss d^3 by 0.54%, d^4 by 0.69%
// and d^2 + d^4 by 0.56% (by hand; the last from the bracket [0.5, 0.625], P 0.3125 and 0.5432,
// interpolated at 0.6016). And a flat valley with a steep wall, 500 d^12, crossing at 0.562 (as
// plastic's ks on the bunny: the profile stays far below the level until it rises at once),
// where false position keeps landing inside (the quadratic's estimate from [0, 1] is 0.03) until
// the side bisects, and the crossing comes from the power law through the bracket's ends (its
// exponent far from 2); three bisections miss it by 6% (0.5285).
class Polynomial final : public optim::Objective {
public:
    Polynomial(double scale, double p, double quartic) : m_scale(scale), m_p(p), m_quartic(quartic) {}
    double operator()(std::span<const double> x) const override {
        const double d = std::abs(x[0] - 1);
        return m_scale * std::pow(d, m_p) + m_quartic * std::pow(d, 4);
    }

private:
    double m_scale, m_p, m_quartic;
};

TEST(ProfileIntervals, CloseInOnTheCrossingOfProfilesThatAreNoQuadratic) {
    const optim::BoxBounds b{{-10}, {10}, {}};
    optim::ProfileOptions o;
    o.threshold = 0.5;
    struct Case {
        double scale, p, quartic;
    };
    for (const auto& [scale, p, quartic] : {Case{1, 1, 0}, {1, 3, 0}, {1, 4, 0}, {1, 2, 1}, {500, 12, 0}}) {
        const auto iv = optim::profile_intervals(Polynomial(scale, p, quartic), b, {1}, 0.0, o);
        const double w = quartic == 0 ? std::pow(o.threshold / scale, 1 / p)
                                      : std::sqrt(0.5 * (std::sqrt(1 + 4 * o.threshold) - 1));
        ASSERT_TRUE(iv[0].low && iv[0].high) << p;
        const double worst = std::max(std::abs(*iv[0].low - (1 - w)), std::abs(*iv[0].high - (1 + w))) / w;
        std::printf("%g d^%g + %g d^4: interval ends within %.2e of the closed form (relative to the half-width)\n",
                    scale, p, quartic, worst);
        EXPECT_LT(worst, 1e-3) << p;
    }
}

// A long narrow valley in four dimensions: f = (x - m)^T H (x - m) with H = B^T D B, B mixing
// the coordinates and D spanning six decades, so that profiling one coordinate moves the others
// far along the valley. The profile of x_j is (c - m_j)^2 / (H^-1)_jj (a quadratic's closed form),
// so the interval at threshold t is m_j +- sqrt(t (H^-1)_jj), with H^-1 = B^-1 D^-1 B^-T by hand
// (B unit lower triangular). Refits of 100 evaluations from the previous point (before session
// 18) ended x_3's lower end 1.7% inside; the defaults' ends must be within 0.5%.
class Valley final : public optim::Objective {
public:
    double operator()(std::span<const double> x) const override {
        double y[4];
        for (int i = 0; i < 4; ++i) {
            y[i] = x[i] - m[i];
            for (int k = 0; k < i; ++k) y[i] -= l[i][k] * (x[k] - m[k]);
        }
        double f = 0;
        for (int i = 0; i < 4; ++i) f += d[i] * y[i] * y[i];
        return f;
    }
    // B = I - L (L strictly lower): y = B (x - m).
    static constexpr double m[4] = {1, -2, 3, 0.5};
    static constexpr double l[4][4] = {{0, 0, 0, 0}, {1.9, 0, 0, 0}, {-1.5, 2.8, 0, 0}, {1.3, -2.6, 1.9, 0}};
    static constexpr double d[4] = {1e-1, 1e5, 1e3, 1e4};
};

TEST(ProfileIntervals, FollowALongNarrowValley) {
    // B^-1 by forward substitution (B unit lower triangular), then (H^-1)_jj = sum_i (B^-1)_ji^2 / d_i.
    double binv[4][4] = {};
    for (int c = 0; c < 4; ++c)
        for (int i = 0; i < 4; ++i) {
            double v = i == c ? 1.0 : 0.0;
            for (int k = 0; k < i; ++k) v += Valley::l[i][k] * binv[k][c];
            binv[i][c] = v;
        }
    const Valley f;
    const optim::BoxBounds b{{-30, -30, -30, -30}, {30, 30, 30, 30}, {}};
    optim::ProfileOptions o;
    o.threshold = 1.0;
    const std::vector<double> best(std::begin(Valley::m), std::end(Valley::m));
    const auto iv = optim::profile_intervals(f, b, best, 0.0, o);
    double worst = 0;
    for (int j = 0; j < 4; ++j) {
        double h = 0;
        for (int i = 0; i < 4; ++i) h += binv[j][i] * binv[j][i] / Valley::d[i];
        const double w = std::sqrt(o.threshold * h);
        ASSERT_TRUE(iv[j].low && iv[j].high) << j;
        EXPECT_NEAR(*iv[j].low, Valley::m[j] - w, 0.005 * w) << j;
        EXPECT_NEAR(*iv[j].high, Valley::m[j] + w, 0.005 * w) << j;
        worst = std::max({worst, std::abs(*iv[j].low - (Valley::m[j] - w)) / w, std::abs(*iv[j].high - (Valley::m[j] + w)) / w});
    }
    std::printf("long narrow valley: interval ends within %.2e of the closed form (relative to the half-width)\n", worst);
}

// The bowl, recording the batches the profiles hand it: the sides' evaluations go through
// evaluate() in batches, one from each running side, and the batches change nothing (the same
// intervals bit for bit as one evaluation at a time through operator(), at 1 and 2 threads). An
// evaluation that throws ends every side and reaches the caller.
class RecordingBowl final : public optim::Objective {
public:
    double operator()(std::span<const double> x) const override {
        ++singles;
        if (throw_after && evaluated.load() >= throw_after) throw optim::Interrupted();
        return bowl(x);
    }
    void evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const override {
        if (throw_after && evaluated.load() >= throw_after) throw optim::Interrupted();
        {
            const std::lock_guard lock(mutex);
            batch_sizes.push_back(xs.size());
        }
        evaluated += xs.size();
        for (std::size_t i = 0; i < xs.size(); ++i) out[i] = bowl(xs[i]);
    }
    Bowl bowl;
    std::size_t throw_after = 0;
    mutable std::atomic<std::size_t> evaluated{0}, singles{0};
    mutable std::mutex mutex;
    mutable std::vector<std::size_t> batch_sizes;
};

// One evaluation at a time, whatever the caller batches: the default evaluate() calls this.
class OneAtATimeBowl final : public optim::Objective {
public:
    double operator()(std::span<const double> x) const override { return bowl(x); }
    void evaluate(std::span<const std::vector<double>> xs, std::span<double> out) const override {
        for (std::size_t i = 0; i < xs.size(); ++i) out[i] = (*this)(xs[i]);
    }
    Bowl bowl;
};

TEST(ProfileIntervals, TheSidesEvaluationsAreBatchedAndChangeNothing) {
    const optim::BoxBounds b{{-10, -10, -10, -10}, {10, 10, 10, 0}, {}};  // x_3: not in the bowl, at its upper bound
    optim::ProfileOptions o;
    o.threshold = 1.0;
    const std::vector<double> best{1, 2, 3, 0};
    RecordingBowl batched;
    const auto iv = optim::profile_intervals(batched, b, best, 0.0, o);
    EXPECT_EQ(batched.singles.load(), 0u) << "every evaluation goes through evaluate()";
    ASSERT_FALSE(batched.batch_sizes.empty());
    // Seven sides evaluate (x_3's upper side has nothing to step into): the first batch holds the
    // first evaluation of each.
    EXPECT_EQ(batched.batch_sizes.front(), 7u);
    std::size_t total = 0, largest = 0;
    for (std::size_t n : batched.batch_sizes) total += n, largest = std::max(largest, n);
    EXPECT_EQ(largest, 7u);
    EXPECT_LT(batched.batch_sizes.size(), total / 2) << "the evaluations came in batches";
    std::size_t reported = 0;
    for (const auto& i : iv) reported += i.evaluations;
    EXPECT_EQ(reported, total);

    const OneAtATimeBowl plain;
    for (int threads : {1, 2}) {
        const ThreadLimit limit(threads);
        const auto one = optim::profile_intervals(plain, b, best, 0.0, o);
        ASSERT_EQ(one.size(), iv.size());
        for (std::size_t j = 0; j < iv.size(); ++j) {
            EXPECT_EQ(one[j].low, iv[j].low) << j << " at " << threads << " threads";
            EXPECT_EQ(one[j].high, iv[j].high) << j << " at " << threads << " threads";
            EXPECT_EQ(one[j].evaluations, iv[j].evaluations) << j;
            EXPECT_EQ(one[j].lowest_x, iv[j].lowest_x) << j;
        }
    }

    RecordingBowl failing;
    failing.throw_after = 40;
    EXPECT_THROW(optim::profile_intervals(failing, b, best, 0.0, o), optim::Interrupted);
    EXPECT_LT(failing.evaluated.load(), 40u + 7u) << "no batch after the failed one";
}

Scene sphere(int size) { return testing::two_light_sphere(size); }

// A smooth relative perturbation of an image, of amplitude `a` (the kind another renderer's or a
// calibration's difference has): 1 + a sin(2 pi (k x / W) + p) cos(2 pi (l y / H) + q), one per channel.
Image perturbed(const Image& img, double a, Rng& rng) {
    Image out = img;
    for (int c = 0; c < 3; ++c) {
        const double k = rng.uniform(0.5, 2), l = rng.uniform(0.5, 2), p = rng.uniform(0, 6.28), q = rng.uniform(0, 6.28);
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                const double f = 1 + a * std::sin(2 * kPi * k * x / img.width + p) *
                                         std::cos(2 * kPi * l * y / img.height + q);
                float& v = out.pixels[(static_cast<std::size_t>(y) * img.width + x) * 3 + c];
                v = static_cast<float>(v * f);
            }
    }
    return out;
}

struct Coverage {
    int profile = 0, noise = 0, total = 0;
};

// Fits `truth` from the reference renderer's image under a perturbation of 1-2%, at a model error
// of 2%, and counts the parameters whose interval holds the truth (profile and noise-only 95%).
void count(const Scene& s, const Material& truth, Rng& rng, Coverage& cov) {
    const RayScene rays(s);
    RenderOptions ro;
    ro.samples_per_pixel = 4;  // the reference renderer with more samples than the fit's tables
    const Image exact = render(s, rays, truth, ro);
    const Target target{"t.exr", perturbed(exact, rng.uniform(0.01, 0.02), rng), false};
    fitting::FitOptions o;
    o.model = truth;
    o.model_error = 0.02;
    const fitting::FitSummary r = fitting::fit({.scene = s, .target = target, .scene_file = "sphere", .truth = truth}, o);
    ASSERT_TRUE(r.intervals);
    const std::vector<double> want = r.space.from_material(truth);
    for (std::size_t k = 0; k < r.intervals->parameters.size(); ++k) {
        const ParameterInterval& iv = r.intervals->parameters[k];
        const double t = want[static_cast<std::size_t>(r.space.index_of(iv.name))];
        const bool in = (!iv.low || *iv.low <= t) && (!iv.high || t <= *iv.high);
        const ParameterUncertainty& u = r.uncertainty.parameters[k];
        const bool in_noise = u.sigma && std::abs(t - u.value) <= 1.96 * *u.sigma;
        cov.profile += in;
        cov.noise += in_noise;
        ++cov.total;
        if (!in)
            std::printf("  outside: %s truth %g, interval [%g, %g]\n", iv.name.c_str(), t, iv.low ? *iv.low : -1.0,
                        iv.high ? *iv.high : -1.0);
    }
}

// The coverage test: over Phong and plastic materials fitted from perturbed reference
// renders, the profile intervals at the matching model error hold the truth for >= 90% of the
// parameters; the noise-only sigma (the linearised covariance, +-1.96 sigma) does not (this is
// the check that the test fails when the interval is replaced by it).
TEST(Intervals, HoldTheTruthOnPerturbedIndependentRenders) {
    const Scene s = sphere(40);
    Rng rng(2026, 12, 15, 0);
    Coverage cov;
    for (int trial = 0; trial < 4; ++trial) {
        const PhongMaterial phong{.kd = {rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8)},
                                  .ks = rng.uniform(0.1, 0.6),
                                  .highlight_angle_deg = rng.uniform(6, 25)};
        count(s, phong, rng, cov);
        const PlasticMaterial plastic{.kd = {rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.8)},
                                      .alpha = rng.uniform(0.05, 0.3),
                                      .eta = rng.uniform(1.3, 1.8),
                                      .ks = rng.uniform(0.5, 1)};
        count(s, plastic, rng, cov);
    }
    const double profile = double(cov.profile) / cov.total, noise = double(cov.noise) / cov.total;
    std::printf("coverage over %d parameters: profile %.0f%%, noise-only sigma %.0f%%\n", cov.total, 100 * profile,
                100 * noise);
    EXPECT_GE(profile, 0.9);
    EXPECT_LT(noise, 0.9);
}

// On the fit path's own exact render the intervals stay narrow: with no model error to allow for,
// under 2% of the value for every parameter the noise-only covariance finds constrained to 1% (on
// this small sphere plastic's eta and ks, which trade along the coating's reflection ks F(eta),
// are not: 2-9%). And for Phong, whose fit path is exact in double precision, with a small model
// error (0.2%: large against the sRGB table's 2e-5, small against the curvature) the objective is
// quadratic, so each interval's width is the quadratic model's, 2 sqrt(threshold_j N (A^-1)_jj)
// with A from the noise-only analysis's central differences (an independent computation), within
// 5% (measured: 0.1%). Plastic's is not checked so: its fit path sums in float (render/plastic.h),
// and at such thresholds that roughness and the kd-eta-ks valley's curvature move the widths by
// 5-60% (measured in Release and RelWithDebInfo alike).
TEST(Intervals, NarrowOnTheFitPathsOwnRenderAndQuadraticWhereTheObjectiveIs) {
    const Scene s = sphere(48);
    const RayScene rays(s);
    for (const Material& truth :
         {Material(PhongMaterial{.kd = {0.6, 0.3, 0.2}, .ks = 0.4, .highlight_angle_deg = 12}),
          Material(PlasticMaterial{.kd = {0.55, 0.3, 0.15}, .alpha = 0.12, .eta = 1.6, .ks = 0.8})}) {
        const ShadingCache cache(s, rays, visible_pixels(s, rays), truth, RenderOptions{});
        const Target target{"t.exr", cache.image(truth), false};
        const bool phong = std::holds_alternative<PhongMaterial>(truth);
        for (double model_error : {0.0, 0.002}) {
            if (model_error > 0 && !phong) continue;  // see above
            fitting::FitOptions o;
            o.model = truth;
            o.model_error = model_error;
            const fitting::FitSummary r = fitting::fit({.scene = s, .target = target, .scene_file = "sphere"}, o);
            ASSERT_TRUE(r.intervals);
            const auto free = r.space.free_indices();
            for (std::size_t k = 0; k < r.intervals->parameters.size(); ++k) {
                const auto& iv = r.intervals->parameters[k];
                const auto& u = r.uncertainty.parameters[k];
                ASSERT_TRUE(iv.low && iv.high && u.sigma) << iv.name;
                EXPECT_LE(*iv.low, iv.value) << iv.name;
                EXPECT_GE(*iv.high, iv.value) << iv.name;
                const double width = *iv.high - *iv.low;
                if (model_error == 0) {
                    if (3.92 * *u.sigma < 0.01 * std::abs(iv.value)) {
                        EXPECT_LT(width, 0.02 * std::abs(iv.value)) << iv.name;
                    }
                    continue;
                }
                const double thr = r.intervals->model_threshold + iv.noise_threshold;
                double quadratic = 2 * std::sqrt(thr * r.uncertainty.pixels * r.uncertainty.inverse_curvature[k]);
                if (r.space.parameters()[free[k]].log) quadratic *= iv.value;  // ln coordinates, to first order
                EXPECT_NEAR(width, quadratic, 0.05 * quadratic) << iv.name;
            }
        }
    }
}

}  // namespace
}  // namespace matfit
