// Test helpers shared by the film, sample-stream and filter tests.
#pragma once

#include "hdrfilm/filters.h"

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace hdrfilm_test {

/// The filter `name` with both radii `width` (< 0: its default).
inline std::unique_ptr<hdrfilm::Filter> make(const std::string& name, double width = -1)
{
    hdrfilm::FilterParams p;
    p.name = name;
    p.xwidth = p.ywidth = width;
    std::string err;
    auto f = hdrfilm::Filter::create(p, err);
    EXPECT_TRUE(f) << err;
    return f;
}

/// Random records (x, y, value...) over a w x h raster.
inline std::vector<float> random_samples(int n, int w, int h, int nch, unsigned seed,
                                         const std::function<float(float, float, int)>& L)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> ux(0, float(w)), uy(0, float(h));
    std::vector<float> r;
    for (int i = 0; i < n; ++i) {
        float x = ux(rng), y = uy(rng);
        r.push_back(x), r.push_back(y);
        for (int c = 0; c < nch; ++c)
            r.push_back(L(x, y, c));
    }
    return r;
}

}  // namespace hdrfilm_test
