// Counter-based random streams: a stream is a pure function of (seed, stream ids), so results do
// not depend on which thread draws them or in what order (STYLE.md habit 3).
#pragma once

#include <cstdint>

namespace matfit {

// SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
constexpr std::uint64_t mix64(std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// xoshiro256** (Blackman & Vigna 2018), seeded through SplitMix64 from a derived key.
class Rng {
public:
    explicit Rng(std::uint64_t seed, std::uint64_t a = 0, std::uint64_t b = 0, std::uint64_t c = 0) {
        std::uint64_t k = mix64(seed);
        k = mix64(k ^ mix64(a + 0x632be59bd9b4e019ULL));
        k = mix64(k ^ mix64(b + 0x8cb92ba72f3d8dd7ULL));
        k = mix64(k ^ mix64(c + 0xd1b54a32d192ed03ULL));
        for (auto& s : m_state) {
            k = mix64(k);
            s = k;
        }
    }

    std::uint64_t next_u64() {
        const std::uint64_t result = rotl(m_state[1] * 5, 7) * 9;
        const std::uint64_t t = m_state[1] << 17;
        m_state[2] ^= m_state[0];
        m_state[3] ^= m_state[1];
        m_state[1] ^= m_state[2];
        m_state[0] ^= m_state[3];
        m_state[2] ^= t;
        m_state[3] = rotl(m_state[3], 45);
        return result;
    }

    // Uniform in [0, 1) with 53 random bits; identical on every platform (unlike <random>'s distributions).
    double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias below 2^-64 * n).
    std::uint64_t below(std::uint64_t n) {
        __extension__ using u128 = unsigned __int128;
        return static_cast<std::uint64_t>((static_cast<u128>(next_u64()) * n) >> 64);
    }

private:
    static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::uint64_t m_state[4];
};

}  // namespace matfit
