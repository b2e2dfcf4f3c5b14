// Helpers shared by the unit tests.
#pragma once

#include "hdrfilm/color.h"

#include <OpenImageIO/imagebuf.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

namespace hdrfilm_test {

inline std::string source_path(const std::string& rel)
{
    return std::string(HDRFILM_SOURCE_DIR) + "/" + rel;
}

inline const hdrfilm::ColorConfig& test_config()
{
    static hdrfilm::ColorConfig cfg;
    static bool loaded = false;
    if (!loaded) {
        std::string err;
        loaded = cfg.load(HDRFILM_TEST_CONFIG, err);
        EXPECT_TRUE(loaded) << err;
    }
    return cfg;
}

/// A float image whose pixel (x, y, c) is f(x, y, c).
inline OIIO::ImageBuf make_image(int w, int h, int nch,
                                 const std::function<float(int, int, int)>& f)
{
    OIIO::ImageBuf img(OIIO::ImageSpec(w, h, nch, OIIO::TypeFloat));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float* p = static_cast<float*>(img.pixeladdr(x, y));
            for (int c = 0; c < nch; ++c)
                p[c] = f(x, y, c);
        }
    return img;
}

inline float px(const OIIO::ImageBuf& img, int x, int y, int c)
{
    return static_cast<const float*>(img.pixeladdr(x, y))[c];
}

inline float& px(OIIO::ImageBuf& img, int x, int y, int c)
{
    return static_cast<float*>(img.pixeladdr(x, y))[c];
}

/// The same size, channels and pixel values (bit for bit), each image read
/// from its own data window's origin.
inline void expect_same_pixels(const OIIO::ImageBuf& a, const OIIO::ImageBuf& b)
{
    ASSERT_EQ(a.spec().width, b.spec().width);
    ASSERT_EQ(a.spec().height, b.spec().height);
    ASSERT_EQ(a.nchannels(), b.nchannels());
    for (int y = 0; y < a.spec().height; ++y)
        for (int x = 0; x < a.spec().width; ++x)
            for (int c = 0; c < a.nchannels(); ++c)
                ASSERT_EQ(px(a, a.spec().x + x, a.spec().y + y, c),
                          px(b, b.spec().x + x, b.spec().y + y, c))
                    << x << "," << y << "," << c;
}

/// Sine-based hash in [0,1): varied, reproducible test values.
inline float hash01(int x, int y, int c)
{
    double v = std::sin(x * 12.9898 + y * 78.233 + c * 37.719) * 43758.5453;
    return float(v - std::floor(v));
}

}  // namespace hdrfilm_test
