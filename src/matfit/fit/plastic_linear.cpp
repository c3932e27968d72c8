#include "matfit/fit/plastic_linear.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "matfit/render/plastic.h"

namespace matfit {
namespace {

constexpr int kAlternations = 8;  // kd', ks <-> La: converged to a few 1e-4 of La on the DiLiGenT ball

double finite_or_zero(double v) { return std::isfinite(v) ? v : 0.0; }

}  // namespace

PlasticLinearSolution solve_plastic_linear(const ShadingCache& cache, const Target& target, const PlasticMaterial& at,
                                           const PlasticLinearProblem& problem) {
    const PlasticCoating& coating = *plastic_coating(at.alpha, at.eta);
    const double fdr = coating.internal_reflectance;
    const bool with_ambient = problem.solve_ambient || !problem.ambient.is_black();
    // The bases through the same cache, in the linear mode (kd' = kd / (1 - Fdr)): kd = 1 - Fdr
    // gives kd' = 1. Exposure is part of both the cache's radiance and Target::linear.
    const std::size_t n = cache.size();
    auto basis = [&](double kd_prime, double ks, double ambient) {
        PlasticMaterial m = at;
        m.nonlinear = false;
        m.kd = Rgb(1, 1, 1) * (kd_prime * (1 - fdr));
        m.ks = ks;
        std::vector<Rgb> out(n);
        const Rgb a(ambient, ambient, ambient);
        cache.shade(m, out, &a);
        return out;
    };
    const std::vector<Rgb> d = basis(1, 0, 0), s = basis(0, 1, 0);
    std::vector<Rgb> da, sa;  // the ambient parts per unit La
    if (with_ambient) {
        da = basis(1, 0, 1);
        sa = basis(0, 1, 1);
        for (std::size_t p = 0; p < n; ++p) {
            da[p] += d[p] * -1.0;
            sa[p] += s[p] * -1.0;
        }
    }
    const auto& pixels = cache.pixels();
    std::vector<std::size_t> used;
    used.reserve(n);
    for (std::size_t p = 0; p < n; ++p)
        if (target.clipped.empty() || !target.clipped[pixels[p]]) used.push_back(p);  // saturated: not linear
    std::vector<Rgb> lin(n);
    for (std::size_t p : used) lin[p] = target.linear(pixels[p]);

    Rgb kdp, ambient = problem.ambient;
    double ks = at.ks;
    for (int iter = 0; iter < (problem.solve_ambient ? kAlternations : 1); ++iter) {
        // kd' and ks given La.
        Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
        Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
        for (std::size_t p : used) {
            for (int c = 0; c < 3; ++c) {
                const double dc = d[p][c] + (with_ambient ? ambient[c] * da[p][c] : 0.0);
                const double sc = s[p][c] + (with_ambient ? ambient[c] * sa[p][c] : 0.0);
                Eigen::Vector4d row = Eigen::Vector4d::Zero();
                row(c) = dc;
                row(3) = sc;
                const double y = problem.solve_ks ? lin[p][c] : lin[p][c] - ks * sc;
                if (!problem.solve_ks) row(3) = 0;
                a.noalias() += row * row.transpose();
                rhs += row * y;
            }
        }
        if (!problem.solve_ks) a(3, 3) = 1;  // ks is not an unknown: keep the system regular
        const Eigen::Vector4d x = a.ldlt().solve(rhs);
        for (int c = 0; c < 3; ++c) kdp[c] = std::max(0.0, finite_or_zero(x(c)));
        if (problem.solve_ks) ks = std::clamp(finite_or_zero(x(3)), problem.ks_lower, problem.ks_upper);
        if (!problem.solve_ambient) break;
        // La given kd' and ks, per channel.
        for (int c = 0; c < 3; ++c) {
            double num = 0, den = 0;
            for (std::size_t p : used) {
                const double g = kdp[c] * da[p][c] + ks * sa[p][c];
                num += g * (lin[p][c] - kdp[c] * d[p][c] - ks * s[p][c]);
                den += g * g;
            }
            ambient[c] = den > 0 ? std::clamp(finite_or_zero(num / den), 0.0, problem.ambient_upper) : 0.0;
        }
    }
    PlasticLinearSolution out{at, ambient};
    out.material.ks = ks;
    for (int c = 0; c < 3; ++c) {
        // Back from kd' to kd (render/plastic.h, PlasticCoating::base).
        const double kd = at.nonlinear ? kdp[c] / (1 + kdp[c] * fdr) : kdp[c] * (1 - fdr);
        out.material.kd[c] = std::clamp(kd, 0.0, 1.0);
    }
    return out;
}

}  // namespace matfit
