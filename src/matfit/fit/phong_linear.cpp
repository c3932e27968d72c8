#include "matfit/fit/phong_linear.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace matfit {

double linear_view_weight(const FitView& view, std::size_t views) {
    if (views <= 1) return 1.0;
    const auto& pixels = view.cache->pixels();
    double sum = 0;
    std::size_t n = 0;
    for (std::uint32_t p : pixels) {
        if (!view.target->clipped.empty() && view.target->clipped[p]) continue;
        const Rgb t = view.target->linear(p);
        sum += t.r * t.r + t.g * t.g + t.b * t.b;
        ++n;
    }
    return sum > 0 ? 1.0 / sum : 0.0;  // 1 / (N mean |t|^2)
}

PhongLinearSolution solve_phong_linear(const ShadingCache& cache, const Target& target, double highlight_angle_deg) {
    const FitView view{&cache, &target, 1.0};
    return solve_phong_linear(std::span<const FitView>(&view, 1), highlight_angle_deg);
}

PhongLinearSolution solve_phong_linear(std::span<const FitView> views, double highlight_angle_deg) {
    Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
    Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
    for (const FitView& view : views) {
        const ShadingCache& cache = *view.cache;
        const Target& target = *view.target;
        // The basis renders through the same cache: kd = e_c (ambient included, ka = kd), then ks = 1.
        std::vector<Rgb> basis[4];
        for (int k = 0; k < 4; ++k) {
            PhongMaterial m;
            m.kd = Rgb(k == 0, k == 1, k == 2);
            m.ks = k == 3 ? 1.0 : 0.0;
            m.highlight_angle_deg = highlight_angle_deg;
            basis[k].resize(cache.size());
            cache.shade(m, basis[k]);
        }
        Eigen::Matrix4d av = Eigen::Matrix4d::Zero();
        Eigen::Vector4d rv = Eigen::Vector4d::Zero();
        const auto& pixels = cache.pixels();
        for (std::size_t p = 0; p < pixels.size(); ++p) {
            if (!target.clipped.empty() && target.clipped[pixels[p]]) continue;  // saturated: not linear
            const Rgb lin = target.linear(pixels[p]);
            for (int c = 0; c < 3; ++c) {
                Eigen::Vector4d row(basis[0][p][c], basis[1][p][c], basis[2][p][c], basis[3][p][c]);
                av.noalias() += row * row.transpose();
                rv += row * lin[c];
            }
        }
        if (views.size() == 1) {
            a = av;
            rhs = rv;
        } else {
            const double w = linear_view_weight(view, views.size());
            a += w * av;
            rhs += w * rv;
        }
    }
    const Eigen::Vector4d x = a.ldlt().solve(rhs);
    PhongLinearSolution s;
    for (int c = 0; c < 3; ++c) s.kd[c] = std::clamp(std::isfinite(x(c)) ? x(c) : 0.0, 0.0, 1.0);
    s.ks = std::clamp(std::isfinite(x(3)) ? x(3) : 0.0, 0.0, 1.0);
    return s;
}

}  // namespace matfit
