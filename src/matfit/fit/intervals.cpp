#include "matfit/fit/intervals.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "matfit/core/color.h"
#include "matfit/core/error.h"
#include "matfit/optim/profile.h"

namespace matfit {

double discrepancy_error(const Target& target, std::span<const std::uint32_t> pixels, double relative) {
    if (pixels.empty()) return 0;
    double sum = 0;
    for (std::uint32_t p : pixels) {
        const Rgb t = target.linear(p);
        const YCbCr y0 = to_ycbcr(encode_for_comparison(t, target.ldr));
        double worst = 0;
        for (double s : {1.0, -1.0}) {
            const YCbCr y = to_ycbcr(encode_for_comparison(t * (1 + s * relative), target.ldr));
            const double d0 = y.y - y0.y, d1 = y.cb - y0.cb, d2 = y.cr - y0.cr;
            worst = std::max(worst, d0 * d0 + d1 * d1 + d2 * d2);
        }
        sum += worst;
    }
    return sum / static_cast<double>(pixels.size());
}

double discrepancy_error(std::span<const FitView> views, double relative) {
    if (views.size() == 1) return discrepancy_error(*views[0].target, views[0].cache->pixels(), relative);
    double sum = 0;
    for (const FitView& v : views) sum += v.weight * discrepancy_error(*v.target, v.cache->pixels(), relative);
    return sum;
}

IntervalReport estimate_intervals(const ResidualObjective& objective, const ParameterSpace& space,
                                  std::span<const FitView> views, const std::vector<double>& best, double best_error,
                                  const UncertaintyReport& uncertainty, double model_error) {
    if (!(model_error >= 0 && model_error <= 0.5)) {
        std::ostringstream os;
        os << "--model-error: " << model_error << ": expected a relative model-data difference in [0, 0.5]";
        throw InputError(os.str());
    }
    const auto t0 = std::chrono::steady_clock::now();
    IntervalReport report;
    report.model_error = model_error;
    report.model_threshold = discrepancy_error(views, model_error);
    double trace = 0;  // tr(T T^T)
    for (const auto& row : bt601::kMatrix)
        for (double v : row) trace += v * v;
    const double sigma = uncertainty.pixel_sigma,
                 n_pixels = static_cast<double>(std::max<std::size_t>(1, objective.pixel_count()));
    report.noise_threshold = 3.84 * sigma * sigma * trace / (3 * n_pixels);
    report.threshold = report.model_threshold + report.noise_threshold;

    const optim::BoxBounds bounds = space.free_bounds();
    optim::ProfileOptions po;
    po.threshold = std::max(report.model_threshold, 1e-300);
    // Per parameter: the noise term, and the first step where the quadratic model crosses,
    // d = sqrt(threshold N (A^-1)_jj).
    for (std::size_t j = 0; j < best.size(); ++j) {
        const double c = j < uncertainty.inverse_curvature.size() ? uncertainty.inverse_curvature[j] : 0.0;
        double noise = report.noise_threshold;
        if (c > 0 && j < uncertainty.parameters.size()) {
            const ParameterUncertainty& u = uncertainty.parameters[j];
            const bool log = space.parameters()[space.free_indices()[j]].log;
            if (const auto sd = log ? u.relative : u.sigma) noise = 3.84 * *sd * *sd / (n_pixels * c);
        }
        po.extra_thresholds.push_back(noise);
        po.first_steps.push_back(c > 0 ? std::sqrt((po.threshold + noise) * n_pixels * c) : 0.0);
    }
    const std::vector<optim::ProfileInterval> prof = optim::profile_intervals(objective, bounds, best, best_error, po);

    const auto free = space.free_indices();
    const std::vector<double> full = space.expand(best);
    report.lowest_error = best_error;
    report.lowest_x = best;
    for (std::size_t j = 0; j < best.size(); ++j) {
        const ParameterInfo& info = space.parameters()[free[j]];
        ParameterInterval iv;
        iv.name = info.name;
        iv.value = full[free[j]];
        auto physical = [&](double c) { return info.log ? std::exp(c) : c; };
        if (prof[j].low) iv.low = physical(*prof[j].low);
        if (prof[j].high) iv.high = physical(*prof[j].high);
        iv.wide = !iv.low || !iv.high || *iv.high - *iv.low > 0.1 * std::abs(iv.value);
        iv.noise_threshold = po.extra_thresholds[j];
        report.evaluations += prof[j].evaluations;
        if (prof[j].lowest < report.lowest_error) {
            report.lowest_error = prof[j].lowest;
            report.lowest_x = prof[j].lowest_x;
        }
        report.parameters.push_back(iv);
    }
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return report;
}

}  // namespace matfit
