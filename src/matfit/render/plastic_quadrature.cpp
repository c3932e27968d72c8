#include "matfit/render/plastic_quadrature.h"

#include <algorithm>
#include <cmath>

#include "matfit/core/fast_math.h"
#include "matfit/core/quadrature.h"
#include "matfit/core/vec.h"

namespace matfit {
namespace {

// The quadrature over the disk of visible normals: Gauss-Legendre in s with the radius r = 1 - (1 -
// s)^2 (which makes the hemisphere's sqrt(1 - r^2) at the rim smooth), the midpoint rule in the
// angle over the half disk t1 >= 0 (the integrands are even in t1: wi lies in the xz plane).
// The masking cuts and total internal reflection are kinks in the integrands, so E and Fdr_int
// converge slowly: over the search box, 24 nodes are within 5.1e-6 (t), 1.2e-3 (E) and 3.2e-3
// (Fdr_int) of 96 nodes, and 96 within 3e-8, 5.4e-5 and 1.3e-4 of 192 (docs/models.md; checked
// against a brute-force sum in tests/render/plastic_test.cpp).

// The integrands at one cosine mu, summed over the disk of normals visible from wi = (sqrt(1 -
// mu^2), 0, mu): n quadrature points (n a multiple of 16: padded with zero weights) at radius r
// and angle (cos_b, sin_b), of weights w, added to t, r_out and r_in.
// The visible normal is Heitz 2018's ("Sampling the GGX distribution of visible normals", JCGT
// 7(4), listing 1) for the disk point (t1, t2): the visible normals' density is uniform over the
// disk, so averaging over it integrates against D_wi(m) = G1(wi, m) max(0, wi.m) D(m) / cos_i.
// Then, as Mitsuba's eval_reflectance / eval_transmittance: the reflection about m seen from
// outside (Fresnel at eta) and from inside (at 1 / eta, total internal reflection beyond the
// critical angle), masked by G1 along the reflected direction, and the refraction into the
// coating (Snell), 1 - F, masked by G1 along the refracted direction. Branch-free (vectorised),
// one division per factor: F = (Ns^2 Dp^2 + Np^2 Ds^2) / (2 Ds^2 Dp^2) (rs = Ns / Ds, rp = Np /
// Dp), G1(z) = 2 / (1 + sqrt(1 + a^2 (1 - z^2) / z^2)) = 2 |z| / (|z| + sqrt(z^2 + a^2 (1 - z^2))).
struct DiskFrame {
    double vh[3], b1[3], b2[3], s;  // the stretched view direction, a basis of its disk, Heitz's s
};

// Acc: the partial sums' type: float for the 24 nodes of a candidate, double for the grid's 96,
// whose 576 points per lane would otherwise round the sums by 1e-6.
template <class Acc>
[[gnu::always_inline]] inline void integrate_disk(const DiskFrame& f, double mu, double alpha, double eta,
                                                  const float* __restrict r, const float* __restrict w,
                                                  const float* __restrict cos_b, const float* __restrict sin_b, int n,
                                                  double sums[3]) {
    // In single precision (16 lanes in the AVX-512 clone): its rounding, 1e-7 relative a term, is
    // below the quadrature's error (5e-6 in t at 24 nodes, above).
    const float sin_i = float(std::sqrt(std::max(0.0, 1 - mu * mu))), a2 = float(alpha * alpha),
                inv_eta = float(1 / eta);
    const float mu_f = float(mu), alpha_f = float(alpha), eta_f = float(eta), fs = float(f.s);
    const float vh0 = float(f.vh[0]), vh1 = float(f.vh[1]), vh2 = float(f.vh[2]), b10 = float(f.b1[0]),
                b11 = float(f.b1[1]), b12 = float(f.b1[2]), b20 = float(f.b2[0]), b21 = float(f.b2[1]),
                b22 = float(f.b2[2]);
    auto fresnel = [](float ns, float ds, float np, float dp) {
        const float ds2 = ds * ds, dp2 = dp * dp;
        return (ns * ns * dp2 + np * np * ds2) / (2.0f * ds2 * dp2);
    };
    auto g1 = [a2](float z) {
        const float z2 = z * z, az = std::abs(z);
        return 2.0f * az / (az + std::sqrt(z2 + a2 * std::max(0.0f, 1 - z2)));
    };
    Acc acc[3][16] = {};  // independent partial sums per lane: vectorised without reassociating
    for (int k0 = 0; k0 < n; k0 += 16)
        for (int i = 0; i < 16; ++i) {
            const int k = k0 + i;
            const float t1 = r[k] * cos_b[k];
            const float t2 = (1 - fs) * std::sqrt(std::max(0.0f, 1 - t1 * t1)) + fs * r[k] * sin_b[k];
            const float z = std::sqrt(std::max(0.0f, 1 - t1 * t1 - t2 * t2));
            const float nx = t1 * b10 + t2 * b20 + z * vh0;
            const float ny = t1 * b11 + t2 * b21 + z * vh1;
            const float nz = std::max(0.0f, t1 * b12 + t2 * b22 + z * vh2);
            const float ex = alpha_f * nx, ey = alpha_f * ny, inv = 1 / std::sqrt(ex * ex + ey * ey + nz * nz);
            const float mx = ex * inv, mz = nz * inv;
            const float c = std::min(1.0f, std::max(1e-12f, sin_i * mx + mu_f * mz));  // wi.m
            // Fresnel from outside (eta > 1: no total internal reflection).
            const float ct = std::sqrt(std::max(0.0f, 1 - (1 - c * c) * inv_eta * inv_eta));
            const float f_out = fresnel(c - eta_f * ct, c + eta_f * ct, eta_f * c - ct, eta_f * c + ct);
            // Fresnel from inside (index eta to 1): 1 beyond the critical angle.
            const float sin_t_in = eta_f * std::sqrt(std::max(0.0f, 1 - c * c));
            const float ct_in = std::sqrt(std::max(0.0f, 1 - sin_t_in * sin_t_in));
            const float f_in =
                sin_t_in >= 1 ? 1.0f
                              : fresnel(eta_f * c - ct_in, eta_f * c + ct_in, c - eta_f * ct_in, c + eta_f * ct_in);
            // The reflected direction's cosine, then the refracted one's: wt = -wi / eta + (c / eta -
            // cos_t) m (wt.m = -cos_t < 0), each masked by G1 where it leaves on its own side.
            const float wr_z = 2.0f * c * mz - mu_f;
            const float wt_z = -mu_f * inv_eta + (c * inv_eta - ct) * mz;
            const float g_r = wr_z > 0 ? g1(wr_z) : 0.0f, g_t = wt_z < 0 ? g1(wt_z) : 0.0f;
            acc[0][i] += w[k] * (1 - f_out) * g_t;
            acc[1][i] += w[k] * f_out * g_r;
            acc[2][i] += w[k] * f_in * g_r;
        }
    for (int q = 0; q < 3; ++q)
        for (int i = 0; i < 16; ++i) sums[q] += acc[q][i];
}

MATFIT_TARGET_CLONES
void integrate_disk_float(const DiskFrame& f, double mu, double alpha, double eta, const float* __restrict r,
                          const float* __restrict w, const float* __restrict cos_b, const float* __restrict sin_b,
                          int n, double sums[3]) {
    integrate_disk<float>(f, mu, alpha, eta, r, w, cos_b, sin_b, n, sums);
}
MATFIT_TARGET_CLONES
void integrate_disk_double(const DiskFrame& f, double mu, double alpha, double eta, const float* __restrict r,
                           const float* __restrict w, const float* __restrict cos_b, const float* __restrict sin_b,
                           int n, double sums[3]) {
    integrate_disk<double>(f, mu, alpha, eta, r, w, cos_b, sin_b, n, sums);
}

}  // namespace

template <int Nodes>
CoatingIntegrals integrate_coating(double alpha, double eta) {
    constexpr int kDiskPoints = (Nodes * Nodes + 15) / 16 * 16;  // padded to whole vectors
    // The quadrature points over the disk, ring by ring (padded with zero weights to whole vectors):
    // radius r = 1 - (1 - s)^2 at the Gauss-Legendre nodes s, weight (1/pi) r dr dphi over the whole
    // disk, dr = 2 (1 - s) ds, the half disk counted twice; the angle phi by the midpoint rule.
    static const struct Disk {
        std::array<float, kDiskPoints> r{}, w{}, cos{}, sin{};
        Disk() {
            const GaussLegendre<Nodes> gl;
            for (int a = 0; a < Nodes; ++a)
                for (int b = 0; b < Nodes; ++b) {
                    const int k = a * Nodes + b;
                    const double phi = kPi * ((b + 0.5) / Nodes - 0.5);  // t1 = r cos phi >= 0
                    r[k] = float(1 - (1 - gl.x[a]) * (1 - gl.x[a]));
                    w[k] = float(gl.w[a] * 2 * (1 - gl.x[a]) * r[k] * 2.0 / Nodes);
                    cos[k] = float(std::cos(phi));
                    sin[k] = float(std::sin(phi));
                }
        }
    } disk;
    CoatingIntegrals c;
    double internal_sum = 0;
    for (int j = 0; j < kCoatingTable; ++j) {
        const double mu = std::max(1e-6, double(j) / (kCoatingTable - 1));
        const Vec3 wi{std::sqrt(1 - mu * mu), 0, mu};
        const Vec3 vh = normalize(Vec3(alpha * wi.x, alpha * wi.y, wi.z));
        const double len2 = vh.x * vh.x + vh.y * vh.y;
        const Vec3 b1 = len2 > 0 ? Vec3(-vh.y, vh.x, 0) / std::sqrt(len2) : Vec3(1, 0, 0);
        const Vec3 b2 = cross(vh, b1);
        const DiskFrame frame{{vh.x, vh.y, vh.z}, {b1.x, b1.y, b1.z}, {b2.x, b2.y, b2.z}, 0.5 * (1 + vh.z)};
        double sums[3] = {0, 0, 0};  // t, r_out, r_in
        (Nodes <= 24 ? integrate_disk_float : integrate_disk_double)(
            frame, mu, alpha, eta, disk.r.data(), disk.w.data(), disk.cos.data(), disk.sin.data(), kDiskPoints, sums);
        c.transmittance[j] = sums[0];
        c.reflectance[j] = sums[1];
        internal_sum += sums[2] * mu;
    }
    // Mitsuba 3: m_internal_reflectance = 2 mean(eval_reflectance(distr, wi, 1 / eta) * mu) over the
    // same 64 cosines (an estimate of 2 int R_int(mu) mu dmu; docs/models.md gives its bias).
    c.internal_reflectance = 2 * internal_sum / kCoatingTable;
    return c;
}

template CoatingIntegrals integrate_coating<24>(double, double);
template CoatingIntegrals integrate_coating<96>(double, double);

}  // namespace matfit
