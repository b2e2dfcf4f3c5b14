// The shared --nonfinite policy.
#include "hdrfilm/nonfinite.h"
#include "util.h"

#include <limits>

using namespace hdrfilm;
using namespace hdrfilm_test;

namespace {
const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();
}

TEST(Nonfinite, FixIsMeanOfFiniteNeighbours)
{
    OIIO::ImageBuf img = make_image(5, 4, 3, [](int x, int y, int c) {
        return float(x * 3 + y * 7 + c);
    });
    OIIO::ImageBuf orig = img.copy(OIIO::TypeFloat);
    px(img, 2, 1, 0) = kNaN;  // two adjacent bad pixels
    px(img, 3, 1, 1) = kInf;
    px(img, 0, 0, 2) = -kInf;  // a corner
    EXPECT_EQ(count_nonfinite(img), 3);
    OIIO::ImageBuf bad = img.copy(OIIO::TypeFloat);
    EXPECT_EQ(repair_nonfinite(img, Nonfinite::Fix), 3);
    EXPECT_EQ(count_nonfinite(img), 0);

    // Independent evaluation: mean of the finite values of that channel in
    // the 3x3 window of the damaged image, the centre excluded.
    auto expected = [&](int x, int y, int c) {
        double sum = 0;
        int n = 0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                int xx = x + dx, yy = y + dy;
                if ((dx || dy) && xx >= 0 && yy >= 0 && xx < 5 && yy < 4
                    && std::isfinite(px(bad, xx, yy, c))) {
                    sum += px(bad, xx, yy, c);
                    ++n;
                }
            }
        return float(sum / n);
    };
    EXPECT_NEAR(px(img, 2, 1, 0), expected(2, 1, 0), 1e-5);
    EXPECT_NEAR(px(img, 3, 1, 1), expected(3, 1, 1), 1e-5);
    EXPECT_NEAR(px(img, 0, 0, 2), expected(0, 0, 2), 1e-5);
    // Everything else untouched, including the finite channels of bad pixels.
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x)
            for (int c = 0; c < 3; ++c) {
                if (!((x == 2 && y == 1 && c == 0) || (x == 3 && y == 1 && c == 1)
                      || (x == 0 && y == 0 && c == 2))) {
                    EXPECT_EQ(px(img, x, y, c), px(orig, x, y, c));
                }
            }
}

TEST(Nonfinite, NoFiniteNeighbourGivesZero)
{
    OIIO::ImageBuf one = make_image(1, 1, 3, [](int, int, int c) { return c == 1 ? kNaN : 2.0f; });
    EXPECT_EQ(repair_nonfinite(one, Nonfinite::Fix), 1);
    EXPECT_EQ(px(one, 0, 0, 1), 0.0f);
    EXPECT_EQ(px(one, 0, 0, 0), 2.0f);
}

TEST(Nonfinite, BlackErrorKeep)
{
    auto damaged = [] {
        OIIO::ImageBuf img = make_image(3, 3, 3, [](int, int, int) { return 1.0f; });
        px(img, 1, 1, 0) = kNaN;
        return img;
    };
    OIIO::ImageBuf a = damaged();
    EXPECT_EQ(repair_nonfinite(a, Nonfinite::Black), 1);
    EXPECT_EQ(px(a, 1, 1, 0), 0.0f);
    EXPECT_EQ(px(a, 1, 1, 1), 1.0f);
    OIIO::ImageBuf b = damaged();
    EXPECT_EQ(repair_nonfinite(b, Nonfinite::Keep), 1);
    EXPECT_TRUE(std::isnan(px(b, 1, 1, 0)));
    OIIO::ImageBuf c = damaged();
    EXPECT_EQ(repair_nonfinite(c, Nonfinite::Error), 1);
    EXPECT_TRUE(std::isnan(px(c, 1, 1, 0)));
    OIIO::ImageBuf clean = make_image(3, 3, 3, [](int, int, int) { return 1.0f; });
    EXPECT_EQ(repair_nonfinite(clean, Nonfinite::Fix), 0);
}

TEST(Nonfinite, ParsePolicy)
{
    Nonfinite p;
    EXPECT_TRUE(parse_name(kNonfinitePolicies, "fix", p));
    EXPECT_EQ(p, Nonfinite::Fix);
    EXPECT_TRUE(parse_name(kNonfinitePolicies, "keep", p));
    EXPECT_EQ(p, Nonfinite::Keep);
    EXPECT_FALSE(parse_name(kNonfinitePolicies, "FIX", p));
    EXPECT_FALSE(parse_name(kNonfinitePolicies, "", p));
    EXPECT_STREQ(name_of(kNonfinitePolicies, Nonfinite::Black), "black");
    EXPECT_EQ(name_list(kNonfinitePolicies), "fix, black, error or keep");
}
