// Branch-free float versions of transcendental functions for hot loops: straight-line arithmetic
// that the compiler vectorises (SSE2 by default, AVX2 or AVX-512 in the runtime-dispatched clones).
#pragma once

#include <bit>
#include <cstdint>

// Compile a hot kernel for the baseline, for x86-64-v3 (AVX2 + FMA) and for x86-64-v4 (AVX-512),
// the loader picking what the CPU runs (GCC target_clones, through an ifunc resolver). The kernels
// are elementwise (no reassociated sums), so the AVX2 and AVX-512 clones give the same bits
// (checked with a build limited to the v3 clone: MATFIT_CLONE_TARGETS, docs/architecture.md).
// ThreadSanitizer builds go without: the instrumented resolver runs during relocation, before
// TSan's runtime, and crashes.
#ifndef MATFIT_CLONE_TARGETS
#define MATFIT_CLONE_TARGETS "arch=x86-64-v4", "arch=x86-64-v3", "default"
#endif
#ifdef MATFIT_NO_TARGET_CLONES
#define MATFIT_TARGET_CLONES
#else
#define MATFIT_TARGET_CLONES [[gnu::target_clones(MATFIT_CLONE_TARGETS)]]
#endif

// Kernels written with AVX-512 intrinsics where the vectoriser cannot express them (a permute as a
// table lookup), chosen at run time with __builtin_cpu_supports and giving the same bits as the
// loops beside them. Off without clones, and with -DMATFIT_NO_AVX512_KERNELS (a build that checks
// the v3 clone alone).
#if defined(__x86_64__) && !defined(MATFIT_NO_TARGET_CLONES) && !defined(MATFIT_NO_AVX512_KERNELS)
#define MATFIT_AVX512_KERNELS 1
#include <immintrin.h>
#endif

namespace matfit {

// c ? 0 : v as a bit mask: GCC 12 leaves the float select `c ? 0.0f : v` as a branch in AVX2
// code, which stops the vectoriser (the loop stays scalar); an integer select it vectorises.
inline float zero_if(bool c, float v) {
    return std::bit_cast<float>(std::bit_cast<std::uint32_t>(v) & (c ? 0u : 0xffffffffu));
}

// c ? a : b as a bit mask (see zero_if).
inline float pick(bool c, float a, float b) {
    const std::uint32_t mask = c ? 0xffffffffu : 0u;
    return std::bit_cast<float>((std::bit_cast<std::uint32_t>(a) & mask) | (std::bit_cast<std::uint32_t>(b) & ~mask));
}

// exp(x) for x in [-87, 88], relative error below 3e-7 (tested against std::exp); 0 below -87
// (rather than a denormal: denormal arithmetic is slow) and exp(88) above 88. Cody-Waite reduction x = n ln2 + r with
// |r| <= ln2 / 2, then the degree-6 minimax polynomial of Cephes' expf (S. Moshier, Cephes Math Library, expf.c), and
// 2^n through the exponent bits.
inline float fast_expf(float x) {
    const bool underflow = x < -87.0f;
    x = x < -87.0f ? -87.0f : (x > 88.0f ? 88.0f : x);
    const float t = x * 1.44269504088896341f + 0.5f;
    int n = static_cast<int>(t);  // floor(t) without a libm call: truncate, then fix negatives
    n -= static_cast<float>(n) > t ? 1 : 0;
    const float fn = static_cast<float>(n);
    float r = x - fn * 0.693359375f;  // ln2 split in two so that fn * C1 is exact
    r = r + fn * 2.12194440e-4f;
    float p = 1.9875691500e-4f;
    p = p * r + 1.3981999507e-3f;
    p = p * r + 8.3334519073e-3f;
    p = p * r + 4.1665795894e-2f;
    p = p * r + 1.6666665459e-1f;
    p = p * r + 5.0000001201e-1f;
    p = p * r * r + r + 1.0f;
    const float e = p * std::bit_cast<float>(static_cast<std::uint32_t>(n + 127) << 23);
    return zero_if(underflow, e);
}

// ln(x) for positive, normal, finite x, absolute error below 1e-7 max(1, |ln x|) (tested against
// std::log). x = 2^e m with m in [sqrt(1/2), sqrt(2)), then ln m = f - f^2 / 2 + f^3 P(f), f = m - 1,
// with the degree-8 polynomial of Cephes' logf (S. Moshier, Cephes Math Library, logf.c), and e ln2
// added in two parts.
inline float fast_logf(float x) {
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
    int e = static_cast<int>(bits >> 23) - 127;
    float m = std::bit_cast<float>((bits & 0x007fffffu) | 0x3f800000u);  // [1, 2)
    const bool high = m > 1.41421356f;
    m = high ? 0.5f * m : m;
    e += high ? 1 : 0;
    const float f = m - 1.0f, z = f * f;
    float p = 7.0376836292e-2f;
    p = p * f - 1.1514610310e-1f;
    p = p * f + 1.1676998740e-1f;
    p = p * f - 1.2420140846e-1f;
    p = p * f + 1.4249322787e-1f;
    p = p * f - 1.6668057665e-1f;
    p = p * f + 2.0000714765e-1f;
    p = p * f - 2.4999993993e-1f;
    p = p * f + 3.3333331174e-1f;
    const float fe = static_cast<float>(e);
    float y = p * f * z - 2.12194440e-4f * fe - 0.5f * z;
    return f + y + 0.693359375f * fe;
}

// x^(-3/2) for x in [2^-84, 2^84] (relative error below 5e-7, tested against std::pow): the
// exponent-bits guess of 1 / sqrt(x) (C. Lomont, "Fast inverse square root", 2003: within 3.5%),
// three Newton steps r (3/2 - x r^2 / 2) (each squares the error), then r^3. Multiplies only: in a
// vectorised loop it stays in the FMA units, where a vector square root and division take 10-16
// cycles each (issue 20).
inline float fast_inv_pow_1_5(float x) {
    float r = std::bit_cast<float>(0x5f375a86u - (std::bit_cast<std::uint32_t>(x) >> 1));
    const float hx = 0.5f * x;
    r = r * (1.5f - hx * r * r);
    r = r * (1.5f - hx * r * r);
    r = r * (1.5f - hx * r * r);
    return r * r * r;
}

// 1 / x for finite x with |x| in [2^-126, 2^125] (relative error below 3e-7, tested against
// division), of either sign: the exponent-bits guess of 1 / |x| (within 12.5%), three Newton steps
// r (2 - |x| r) (each squares the error), the sign put back. Zero and other inputs outside the
// range give no useful value (NaN or a wrong one): callers select such lanes away.
inline float fast_reciprocal(float x) {
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(x), sign = bits & 0x80000000u;
    const float a = std::bit_cast<float>(bits ^ sign);
    float r = std::bit_cast<float>(0x7ef311c3u - (bits ^ sign));
    r = r * (2.0f - a * r);
    r = r * (2.0f - a * r);
    r = r * (2.0f - a * r);
    return std::bit_cast<float>(std::bit_cast<std::uint32_t>(r) | sign);
}

}  // namespace matfit
