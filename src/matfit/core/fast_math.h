// Branch-free float versions of transcendental functions for hot loops: straight-line arithmetic
// that the compiler vectorises (SSE2 by default, AVX2 or AVX-512 in the runtime-dispatched clones).
#pragma once

#include <bit>
#include <cstdint>

// Compile a hot kernel for the baseline and for x86-64-v3 (AVX2 + FMA), the loader picking what
// the CPU runs (GCC target_clones, through an ifunc resolver). ThreadSanitizer builds go without:
// the instrumented resolver runs during relocation, before TSan's runtime, and crashes.
#ifdef MATFIT_NO_TARGET_CLONES
#define MATFIT_TARGET_CLONES
#else
#define MATFIT_TARGET_CLONES [[gnu::target_clones("arch=x86-64-v3", "default")]]
#endif

namespace matfit {

// exp(x) for x in [-87, 88], relative error below 3e-7 (tested against std::exp); 0 below -87
// (rather than a denormal: denormal arithmetic is slow) and exp(88) above 88. Cody-Waite reduction x = n ln2 + r with |r| <= ln2 / 2, then the degree-6 minimax
// polynomial of Cephes' expf (S. Moshier, Cephes Math Library, expf.c), and 2^n through the
// exponent bits.
inline float fast_expf(float x) {
    const bool underflow = x < -87.0f;
    x = underflow ? -87.0f : (x > 88.0f ? 88.0f : x);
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
    return underflow ? 0.0f : e;
}

}  // namespace matfit
