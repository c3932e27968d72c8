#include "matfit/fit/plastic_linear.h"
#include "matfit/fit/phong_linear.h"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>

#include "matfit/render/plastic.h"

namespace matfit {
namespace {

// kd', ks <-> La alternations at most (each costs nothing: inner products): the two blocks are
// nearly collinear on a convex object (La A looks like more kd' D), so convergence is slow.
constexpr int kAlternations = 20000;

double finite_or_zero(double v) { return std::isfinite(v) ? v : 0.0; }

}  // namespace

PlasticLinearSolver::PlasticLinearSolver(const ShadingCache& cache, const Target& target)
    : PlasticLinearSolver(std::span<const FitView>(std::array<FitView, 1>{FitView{&cache, &target, 1.0}})) {}

PlasticLinearSolver::PlasticLinearSolver(std::span<const FitView> views) {
    for (const FitView& fv : views) {
        View v;
        v.cache = fv.cache;
        v.weight = linear_view_weight(fv, views.size());
        const auto& pixels = fv.cache->pixels();
        for (std::size_t p = 0; p < pixels.size(); ++p) {
            if (!fv.target->clipped.empty() && fv.target->clipped[pixels[p]]) continue;  // saturated: not linear
            v.used.push_back(static_cast<std::uint32_t>(p));
            v.linear.push_back(fv.target->linear(pixels[p]));
        }
        for (auto& b : v.basis) b.resize(fv.cache->size());
        m_views.push_back(std::move(v));
    }
}

PlasticLinearSolution solve_plastic_linear(const ShadingCache& cache, const Target& target, const PlasticMaterial& at,
                                           const PlasticLinearProblem& problem) {
    return PlasticLinearSolver(cache, target).solve(at, problem);
}

PlasticLinearSolution PlasticLinearSolver::solve(const PlasticMaterial& at, const PlasticLinearProblem& problem) {
    const PlasticCoating& coating = *plastic_coating(at.alpha, at.eta);
    const double fdr = coating.internal_reflectance;
    const bool with_ambient = problem.solve_ambient || !problem.ambient.is_black();
    // The bases through the same cache, in the linear mode (kd' = kd / (1 - Fdr)): kd = 1 - Fdr
    // gives kd' = 1. Exposure is part of both the cache's radiance and Target::linear.
    auto shade = [&](const ShadingCache& cache, std::vector<Rgb>& out, double kd_prime, double ks, double ambient) {
        PlasticMaterial m = at;
        m.nonlinear = false;
        m.kd = Rgb(1, 1, 1) * (kd_prime * (1 - fdr));
        m.ks = ks;
        const Rgb a(ambient, ambient, ambient);
        cache.shade_blocks(
            m,
            [&](std::size_t begin, std::span<const Rgb> block) {
                std::copy(block.begin(), block.end(), out.begin() + static_cast<std::ptrdiff_t>(begin));
            },
            true, &a);
    };
    // Per channel the inner products of the bases and the target over the pixels that count; the
    // alternation below then costs nothing per step.
    enum { D, A, S, E, Y, kTerms };
    double dot[3][kTerms][kTerms] = {};
    const int terms = with_ambient ? kTerms : 0;
    for (View& view : m_views) {
        auto& d = view.basis[0];
        auto& s = view.basis[1];
        auto& da = view.basis[2];
        auto& sa = view.basis[3];
        shade(*view.cache, d, 1, 0, 0);
        shade(*view.cache, s, 0, 1, 0);
        if (with_ambient) {  // the ambient parts per unit La
            shade(*view.cache, da, 1, 0, 1);
            shade(*view.cache, sa, 0, 1, 1);
            for (std::size_t p = 0; p < d.size(); ++p) {
                da[p] += d[p] * -1.0;
                sa[p] += s[p] * -1.0;
            }
        }
        double vdot[3][kTerms][kTerms] = {};
        for (std::size_t u = 0; u < view.used.size(); ++u) {
            const std::size_t p = view.used[u];
            for (int c = 0; c < 3; ++c) {
                const double vd = d[p][c], vs = s[p][c], vy = view.linear[u][c];
                auto& t = vdot[c];
                t[D][D] += vd * vd;
                t[D][S] += vd * vs;
                t[S][S] += vs * vs;
                t[D][Y] += vd * vy;
                t[S][Y] += vs * vy;
                if (terms) {
                    const double va = da[p][c], ve = sa[p][c];
                    t[A][A] += va * va;
                    t[A][E] += va * ve;
                    t[E][E] += ve * ve;
                    t[D][A] += vd * va;
                    t[D][E] += vd * ve;
                    t[A][S] += va * vs;
                    t[S][E] += vs * ve;
                    t[A][Y] += va * vy;
                    t[E][Y] += ve * vy;
                }
            }
        }
        for (int c = 0; c < 3; ++c)
            for (int i = 0; i < kTerms; ++i)
                for (int j = 0; j < kTerms; ++j)
                    dot[c][i][j] = m_views.size() == 1 ? vdot[c][i][j] : dot[c][i][j] + view.weight * vdot[c][i][j];
    }
    for (auto& t : dot)  // the products used below in either order
        for (int i = 0; i < kTerms; ++i)
            for (int j = 0; j < i; ++j) t[i][j] = t[j][i] = t[j][i] + t[i][j];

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
