#include "matfit/render/fresnel_basis.h"

#include <algorithm>

#include <Eigen/SVD>

#include "matfit/render/bssrdf.h"

namespace matfit {

FresnelBasis::FresnelBasis(double eta_min, double eta_max) : m_v(static_cast<std::size_t>(kCosines) * kSize) {
    constexpr int kEtas = 33;
    Eigen::MatrixXd a(kEtas, kCosines);
    for (int i = 0; i < kEtas; ++i) {
        const double eta = eta_min + (eta_max - eta_min) * i / (kEtas - 1);
        for (int j = 0; j < kCosines; ++j) a(i, j) = fresnel_ft(eta, static_cast<double>(j) / (kCosines - 1));
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinV);
    for (int j = 0; j < kCosines; ++j)
        for (int m = 0; m < kSize; ++m) m_v[static_cast<std::size_t>(j) * kSize + m] = svd.matrixV()(j, m);
}

void FresnelBasis::add(double c, double w, double* out) const {
    const double x = std::clamp(c, 0.0, 1.0) * (kCosines - 1);
    const int j = std::min(kCosines - 2, static_cast<int>(x));
    const double u = x - j;
    const double* v0 = &m_v[static_cast<std::size_t>(j) * kSize];
    for (int m = 0; m < kSize; ++m) out[m] += w * ((1 - u) * v0[m] + u * v0[kSize + m]);
}

std::array<double, FresnelBasis::kSize> FresnelBasis::coefficients(double eta, bool diffuse_entry) const {
    std::array<double, kSize> a{};
    for (int j = 0; j < kCosines; ++j) {
        const double ft = diffuse_entry ? 1.0 : fresnel_ft(eta, static_cast<double>(j) / (kCosines - 1));
        for (int m = 0; m < kSize; ++m) a[m] += ft * m_v[static_cast<std::size_t>(j) * kSize + m];
    }
    return a;
}

}  // namespace matfit
