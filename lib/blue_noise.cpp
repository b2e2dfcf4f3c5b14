// The blue-noise threshold mask hdrdither uses.  See dither.h.
#include "hdrfilm/dither.h"

#include <algorithm>
#include <cmath>

namespace hdrfilm {

namespace {

// SplitMix64, for the initial random pattern (a fixed seed: the same mask
// on every build).
uint64_t splitmix(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

}  // namespace

// Void-and-cluster (Ulichney, "The void-and-cluster method for dither array
// generation", SPIE 1993): energy is a toroidal Gaussian (sigma 1.5) sum over
// the set pixels; the tightest cluster is the set pixel of highest energy,
// the largest void the empty pixel of lowest.
std::vector<uint16_t> make_blue_noise_mask()
{
    constexpr int S = kBlueNoiseSize, N = S * S;
    constexpr double sigma = 1.5;
    std::vector<float> kernel(N);
    for (int dy = 0; dy < S; ++dy)
        for (int dx = 0; dx < S; ++dx) {
            int ddx = std::min(dx, S - dx), ddy = std::min(dy, S - dy);
            kernel[dy * S + dx] = float(std::exp(-(ddx * ddx + ddy * ddy) / (2 * sigma * sigma)));
        }
    std::vector<uint8_t> on(N, 0);
    std::vector<float> energy(N, 0.0f);
    auto toggle = [&](int i, float sign) {
        const int iy = i / S, ix = i % S;
        for (int y = 0; y < S; ++y) {
            const float* krow = &kernel[((y - iy + S) % S) * S];
            float* erow = &energy[y * S];
            for (int x = 0; x < S; ++x)
                erow[x] += sign * krow[(x - ix + S) % S];
        }
    };
    auto extreme = [&](uint8_t want, bool highest) {
        int best = -1;
        for (int i = 0; i < N; ++i)
            if (on[i] == want
                && (best < 0 || (highest ? energy[i] > energy[best] : energy[i] < energy[best])))
                best = i;
        return best;
    };

    // Initial binary pattern: 10% of the pixels, at random (fixed seed),
    // then moved from tightest cluster to largest void until stable.
    const int ones = N / 10;
    int placed = 0;
    for (uint64_t k = 0; placed < ones; ++k) {
        int i = int(splitmix(k) % N);
        if (!on[i]) {
            on[i] = 1;
            toggle(i, +1);
            ++placed;
        }
    }
    for (int iter = 0; iter < 4 * N; ++iter) {
        int cluster = extreme(1, true);
        on[cluster] = 0;
        toggle(cluster, -1);
        int v = extreme(0, false);
        on[v] = 1;
        toggle(v, +1);
        if (v == cluster)
            break;
    }
    const std::vector<uint8_t> initial = on;
    const std::vector<float> initial_energy = energy;
    std::vector<uint16_t> rank(N, 0);

    // Phase 1: remove tightest clusters, ranks ones-1 .. 0.
    for (int r = ones - 1; r >= 0; --r) {
        int c = extreme(1, true);
        on[c] = 0;
        toggle(c, -1);
        rank[c] = uint16_t(r);
    }
    // Phase 2: fill largest voids up to half, ranks ones .. N/2-1.
    on = initial;
    energy = initial_energy;
    for (int r = ones; r < N / 2; ++r) {
        int v = extreme(0, false);
        on[v] = 1;
        toggle(v, +1);
        rank[v] = uint16_t(r);
    }
    // Phase 3: past half, the empty pixels are the minority: fill the
    // tightest cluster of empty pixels, with energy taken over them.
    std::fill(energy.begin(), energy.end(), 0.0f);
    for (int i = 0; i < N; ++i)
        if (!on[i])
            toggle(i, +1);
    for (int r = N / 2; r < N; ++r) {
        int c = extreme(0, true);
        on[c] = 1;
        toggle(c, -1);
        rank[c] = uint16_t(r);
    }
    return rank;
}


}  // namespace hdrfilm
