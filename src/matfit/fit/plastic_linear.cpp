#include "matfit/fit/plastic_linear.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "matfit/render/plastic.h"

namespace matfit {
namespace {

// kd', ks <-> La alternations at most (each costs nothing: inner products): the two blocks are
// nearly collinear on a convex object (La A looks like more kd' D), so convergence is slow.
constexpr int kAlternations = 20000;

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
    // Per channel the inner products of the bases and the target over the pixels (clipped ones
    // left out: saturated, not linear); the alternation below then costs nothing per step.
    enum { D, A, S, E, Y, kTerms };
    double dot[3][kTerms][kTerms] = {};
    for (std::size_t p = 0; p < n; ++p) {
        if (!target.clipped.empty() && target.clipped[pixels[p]]) continue;
        const Rgb lin = target.linear(pixels[p]);
        for (int c = 0; c < 3; ++c) {
            const double v[kTerms] = {d[p][c], with_ambient ? da[p][c] : 0.0, s[p][c], with_ambient ? sa[p][c] : 0.0,
                                      lin[c]};
            for (int i = 0; i < kTerms; ++i)
                for (int j = 0; j < kTerms; ++j) dot[c][i][j] += v[i] * v[j];
        }
    }

    Rgb kdp, ambient = problem.ambient;
    double ks = at.ks;
    const int steps = problem.solve_ambient ? kAlternations : 1;
    for (int iter = 0; iter < steps; ++iter) {
        // kd' and ks given La: the bases P = D + La A and Q = S + La E, 4 x 4 normal equations.
        Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
        Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
        for (int c = 0; c < 3; ++c) {
            const auto& t = dot[c];
            const double l = with_ambient ? ambient[c] : 0.0;
            const double pp = t[D][D] + 2 * l * t[D][A] + l * l * t[A][A];
            const double qq = t[S][S] + 2 * l * t[S][E] + l * l * t[E][E];
            const double pq = t[D][S] + l * (t[D][E] + t[A][S]) + l * l * t[A][E];
            const double py = t[D][Y] + l * t[A][Y], qy = t[S][Y] + l * t[E][Y];
            m(c, c) = pp;
            rhs(c) = problem.solve_ks ? py : py - ks * pq;
            if (problem.solve_ks) {
                m(c, 3) = m(3, c) = pq;
                m(3, 3) += qq;
                rhs(3) += qy;
            }
        }
        if (!problem.solve_ks) m(3, 3) = 1;  // ks is not an unknown: keep the system regular
        const Eigen::Vector4d x = m.ldlt().solve(rhs);
        const Rgb before = ambient;
        for (int c = 0; c < 3; ++c) kdp[c] = std::max(0.0, finite_or_zero(x(c)));
        if (problem.solve_ks) ks = std::clamp(finite_or_zero(x(3)), problem.ks_lower, problem.ks_upper);
        if (!problem.solve_ambient) break;
        // La given kd' and ks, per channel: the residual Y - kd' D - ks S against G = kd' A + ks E.
        for (int c = 0; c < 3; ++c) {
            const auto& t = dot[c];
            const double k = kdp[c];
            const double gg = k * k * t[A][A] + 2 * k * ks * t[A][E] + ks * ks * t[E][E];
            const double gr = k * t[A][Y] + ks * t[E][Y] - k * (k * t[A][D] + ks * t[E][D]) -
                              ks * (k * t[A][S] + ks * t[E][S]);
            ambient[c] = gg > 0 ? std::clamp(finite_or_zero(gr / gg), 0.0, problem.ambient_upper) : 0.0;
        }
        if (std::abs(ambient.r - before.r) + std::abs(ambient.g - before.g) + std::abs(ambient.b - before.b) <
            1e-13 * (1 + ambient.r + ambient.g + ambient.b))
            break;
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
