#include "matfit/fit/uncertainty.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "matfit/core/error.h"

namespace matfit {

UncertaintyReport estimate_uncertainty(const ResidualObjective& objective, const ParameterSpace& space,
                                       const std::vector<double>& best, double sigma_floor) {
    const optim::BoxBounds bounds = space.free_bounds();
    const std::size_t n = best.size();
    MATFIT_CHECK_EQ(n, bounds.dimension());
    UncertaintyReport report;
    const std::vector<double> r0 = objective.residuals(best);
    const std::size_t m = r0.size(), pixels = m / 3;
    report.evaluations = 1;

    // Jacobian columns by central differences (one-sided at a bound), steps 1e-4 of the box width.
    std::vector<std::vector<double>> jac(n);
    for (std::size_t j = 0; j < n; ++j) {
        const double h = 1e-4 * (bounds.upper[j] - bounds.lower[j]);
        std::vector<double> lo = best, hi = best;
        hi[j] = std::min(best[j] + h, bounds.upper[j]);
        lo[j] = std::max(best[j] - h, bounds.lower[j]);
        const std::vector<double> rh = objective.residuals(hi), rl = objective.residuals(lo);
        report.evaluations += 2;
        jac[j].resize(m);
        for (std::size_t i = 0; i < m; ++i) jac[j][i] = (rh[i] - rl[i]) / (hi[j] - lo[j]);
    }

    // Y'CbCr = T R'G'B' (BT.601, as in to_ycbcr): noise sigma on R'G'B' is sigma^2 T T^T on Y'CbCr.
    Eigen::Matrix3d t;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) t(i, j) = bt601::kMatrix[i][j];
    const Eigen::Matrix3d s = t * t.transpose(), s_inv = s.inverse();
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    Eigen::MatrixXd mm = a;
    double chi2 = 0;
    for (std::size_t p = 0; p < pixels; ++p) {
        Eigen::Matrix<double, 3, Eigen::Dynamic> jp(3, static_cast<Eigen::Index>(n));
        for (std::size_t j = 0; j < n; ++j)
            for (int c = 0; c < 3; ++c)
                jp(c, static_cast<Eigen::Index>(j)) = jac[j][3 * p + static_cast<std::size_t>(c)];
        a.noalias() += jp.transpose() * jp;
        mm.noalias() += jp.transpose() * s * jp;
        const Eigen::Vector3d rp(r0[3 * p], r0[3 * p + 1], r0[3 * p + 2]);
        chi2 += rp.dot(s_inv * rp);
    }
    const double dof = std::max<double>(1.0, static_cast<double>(m) - static_cast<double>(n));
    report.residual_sigma = std::sqrt(chi2 / dof);
    report.pixel_sigma = std::max(report.residual_sigma, sigma_floor);
    const double sigma2 = report.pixel_sigma * report.pixel_sigma;

    // A^-1 on its well-conditioned subspace; parameters loading on the null directions are unconstrained.
    // The fit path shades in single precision, so a residual carries rounding of up to 2^-24 of
    // an encoded value (<= 1), and a difference quotient over 2h = 2e-4 of the box up to
    // 2^-24 / 2e-4 = 3e-4 of a unit column: eigenvalues below (3e-4)^2 ~ 1e-7 of the largest can be
    // that noise alone (an exact degeneracy measures 4e-8 on the bunny, CliExposure). Null
    // directions: below 1e-6 of the largest, ten times that floor.
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a);
    const Eigen::VectorXd lambda = eig.eigenvalues();
    const Eigen::MatrixXd v = eig.eigenvectors();
    const double lambda_max = std::max(lambda.maxCoeff(), 0.0);
    constexpr double kNullRatio = 1e-6;
    Eigen::MatrixXd a_inv = Eigen::MatrixXd::Zero(a.rows(), a.cols());
    std::vector<bool> degenerate(n, false);
    for (Eigen::Index k = 0; k < lambda.size(); ++k) {
        if (lambda(k) > kNullRatio * lambda_max && lambda_max > 0) {
            a_inv.noalias() += v.col(k) * v.col(k).transpose() / lambda(k);
        } else {
            for (std::size_t j = 0; j < n; ++j)
                if (std::abs(v(static_cast<Eigen::Index>(j), k)) > 0.1) degenerate[j] = true;
        }
    }
    const Eigen::MatrixXd cov = sigma2 * a_inv * mm * a_inv;
    report.pixels = pixels;
    for (std::size_t j = 0; j < n; ++j)
        report.inverse_curvature.push_back(degenerate[j] ? 0.0
                                                         : a_inv(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(j)));

    const auto free = space.free_indices();
    const std::vector<double> full = space.expand(best);
    for (std::size_t j = 0; j < n; ++j) {
        const ParameterInfo& info = space.parameters()[free[j]];
        ParameterUncertainty u;
        u.name = info.name;
        u.value = full[free[j]];
        const auto jj = static_cast<Eigen::Index>(j);
        const double sd = std::sqrt(std::max(cov(jj, jj), 0.0));  // search coordinates
        if (!degenerate[j]) {
            u.sigma = info.log ? u.value * sd : sd;
            u.relative = info.log ? sd : (u.value != 0 ? sd / std::abs(u.value) : std::optional<double>{});
            u.constrained = info.log ? sd <= 0.1 : sd <= 0.05 * (bounds.upper[j] - bounds.lower[j]);
        } else {
            u.constrained = false;
        }
        // Correlation from A^-1 (plus the null directions, where it is +-1 by construction).
        Eigen::MatrixXd corr_src = a_inv;
        for (Eigen::Index k = 0; k < lambda.size(); ++k)
            if (!(lambda(k) > kNullRatio * lambda_max && lambda_max > 0)) corr_src += 1e6 * v.col(k) * v.col(k).transpose();
        for (std::size_t i = 0; i < n; ++i) {
            if (i == j) continue;
            const auto ii = static_cast<Eigen::Index>(i);
            const double d = std::sqrt(corr_src(ii, ii) * corr_src(jj, jj));
            const double rho = d > 0 ? corr_src(ii, jj) / d : 0.0;
            if (std::abs(rho) > 0.9 && std::abs(rho) > std::abs(u.correlation)) {
                u.correlation = rho;
                u.correlated_with = space.parameters()[free[i]].name;
            }
        }
        report.parameters.push_back(u);
    }
    return report;
}

}  // namespace matfit
