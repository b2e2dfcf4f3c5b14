// hdrgamma's display step against independent formulas.
#include "hdrfilm/display.h"
#include "util.h"

#include <OpenImageIO/filesystem.h>

#include <array>
#include <cfloat>
#include <cstdio>
#include <fstream>
#include <map>

using namespace hdrfilm;
using namespace hdrfilm_test;

namespace {

// IEC 61966-2-1 sRGB encoding, written out.
double srgb_encode(double v)
{
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
}

// SMPTE ST 2084 inverse EOTF of L cd/m^2.
double pq_encode(double nits)
{
    const double m1 = 2610.0 / 16384, m2 = 2523.0 / 4096 * 128;
    const double c1 = 3424.0 / 4096, c2 = 2413.0 / 4096 * 32, c3 = 2392.0 / 4096 * 32;
    double y = std::pow(nits / 10000.0, m1);
    return std::pow((c1 + c2 * y) / (1 + c3 * y), m2);
}

// pbrt's RGBToXYZ (Rec.709 primaries, D65).
void pbrt_rgb_to_xyz(const float rgb[3], float xyz[3])
{
    xyz[0] = 0.412453f * rgb[0] + 0.357580f * rgb[1] + 0.180423f * rgb[2];
    xyz[1] = 0.212671f * rgb[0] + 0.715160f * rgb[1] + 0.072169f * rgb[2];
    xyz[2] = 0.019334f * rgb[0] + 0.119193f * rgb[1] + 0.950227f * rgb[2];
}

OIIO::ImageBuf encode(OIIO::ImageBuf img, const std::string& cs, const DisplayParams& p,
                      int nthreads = 0)
{
    EXPECT_TRUE(display_encode(img, img, test_config(), cs, p, {}, nthreads)) << img.geterror();
    return img;
}

OIIO::ImageBuf one_pixel(float r, float g, float b)
{
    return make_image(1, 1, 3, [=](int, int, int c) { return c == 0 ? r : c == 1 ? g : b; });
}

}  // namespace

TEST(Display, D65WhiteInXYZIsDisplayWhite)
{
    OIIO::ImageBuf out = encode(one_pixel(0.95047f, 1.0f, 1.08883f), "CIE-XYZ-D65", {});
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(px(out, 0, 0, c), 1.0f, 2e-4) << c;
    EXPECT_EQ(out.spec().get_string_attribute("oiio:ColorSpace"), "sRGB - Display");
}

TEST(Display, EighteenPercentGreyOnSRGB)
{
    OIIO::ImageBuf out = encode(one_pixel(0.18f, 0.18f, 0.18f), "lin_rec709", {});
    EXPECT_NEAR(srgb_encode(0.18), 0.4613, 1e-4);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(px(out, 0, 0, c), 0.4613f, 1e-4);
}

TEST(Display, SRGBRampAgainstExactFormula)
{
    OIIO::ImageBuf ramp = make_image(1001, 1, 3, [](int x, int, int) { return x / 1000.0f; });
    OIIO::ImageBuf out = encode(ramp, "lin_rec709", {});
    double worst = 0;
    for (int x = 0; x <= 1000; ++x)
        for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(px(out, x, 0, c) - srgb_encode(x / 1000.0)));
    // pbrt's Rec.709 matrix against OCIO's builtin one differ by ~1e-4.
    EXPECT_LT(worst, 3e-4);
}

TEST(Display, SameSceneInXYZAndRec709GivesSameOutput)
{
    OIIO::ImageBuf rgb = make_image(32, 8, 3, [](int x, int y, int c) {
        return 2.0f * hash01(x, y, c);  // partly out of [0,1]: gamut scale engages
    });
    OIIO::ImageBuf xyz = rgb.copy(OIIO::TypeFloat);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 32; ++x)
            pbrt_rgb_to_xyz(static_cast<float*>(rgb.pixeladdr(x, y)),
                            static_cast<float*>(xyz.pixeladdr(x, y)));
    for (const char* display : {"sRGB", "Rec.1886", "Display-P3", "Rec.2100-PQ"}) {
        DisplayParams p;
        p.display = display;
        OIIO::ImageBuf a = encode(rgb, "lin_rec709", p);
        OIIO::ImageBuf b = encode(xyz, "CIE-XYZ-D65", p);
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 32; ++x)
                for (int c = 0; c < 3; ++c)
                    ASSERT_NEAR(px(a, x, y, c), px(b, x, y, c), 1e-4) << display;
    }
}

TEST(Display, GamutScaleIsPbrtsRule)
{
    // (2, 0.5, -0.1): max 2 > 1 -> (1, 0.25, -0.05) -> negatives to 0.
    OIIO::ImageBuf out = encode(one_pixel(2.0f, 0.5f, -0.1f), "lin_rec709", {});
    EXPECT_NEAR(px(out, 0, 0, 0), srgb_encode(1.0), 3e-4);
    EXPECT_NEAR(px(out, 0, 0, 1), srgb_encode(0.25), 3e-4);
    EXPECT_NEAR(px(out, 0, 0, 2), 0.0, 3e-4);
    // In gamut: untouched.
    OIIO::ImageBuf in = encode(one_pixel(0.5f, 0.25f, 0.125f), "lin_rec709", {});
    EXPECT_NEAR(px(in, 0, 0, 0), srgb_encode(0.5), 3e-4);
    EXPECT_NEAR(px(in, 0, 0, 2), srgb_encode(0.125), 3e-4);
}

TEST(Display, GamutClipClampsEachChannel)
{
    DisplayParams p;
    p.gamut = Gamut::Clip;
    OIIO::ImageBuf out = encode(one_pixel(2.0f, 0.5f, -0.1f), "lin_rec709", p);
    EXPECT_NEAR(px(out, 0, 0, 0), 1.0, 3e-4);
    EXPECT_NEAR(px(out, 0, 0, 1), srgb_encode(0.5), 3e-4);
    EXPECT_NEAR(px(out, 0, 0, 2), 0.0, 3e-4);
}

TEST(Display, InGamutEqualsTheSingleOCIOTransform)
{
    auto cfg = test_config().config();
    auto dvt = OCIO::DisplayViewTransform::Create();
    dvt->setSrc("ACEScg");
    dvt->setDisplay("Display-P3");
    dvt->setView("Standard");
    auto single = cfg->getProcessor(dvt)->getDefaultCPUProcessor();
    // Small values: in gamut of P3 after conversion from ACEScg.
    OIIO::ImageBuf img = make_image(16, 16, 3, [](int x, int y, int c) {
        return 0.2f + 0.3f * hash01(x, y, c);
    });
    for (Gamut g : {Gamut::Scale, Gamut::None}) {
        DisplayParams p;
        p.display = "Display-P3";
        p.gamut = g;
        OIIO::ImageBuf out = encode(img, "ACEScg", p);
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 16; ++x) {
                float rgb[3] = {px(img, x, y, 0), px(img, x, y, 1), px(img, x, y, 2)};
                single->applyRGB(rgb);
                for (int c = 0; c < 3; ++c)
                    ASSERT_NEAR(px(out, x, y, c), rgb[c], 2e-5);
            }
    }
}

TEST(Display, PQPeakNits)
{
    DisplayParams p;
    p.display = "Rec.2100-PQ";
    OIIO::ImageBuf a = encode(one_pixel(1, 1, 1), "lin_rec2020", p);
    EXPECT_NEAR(px(a, 0, 0, 1), pq_encode(100), 1e-3);
    p.peak_nits = 1000;
    OIIO::ImageBuf b = encode(one_pixel(1, 1, 1), "lin_rec2020", p);
    EXPECT_NEAR(px(b, 0, 0, 1), pq_encode(1000), 1e-3);
    OIIO::ImageBuf c = encode(one_pixel(0.5f, 0.5f, 0.5f), "lin_rec2020", p);
    EXPECT_NEAR(px(c, 0, 0, 0), pq_encode(500), 1e-3);
}

TEST(Display, PlainGammaIsPowerLaw)
{
    DisplayParams p;
    p.gamma = 2.2f;
    OIIO::ImageBuf img = make_image(50, 1, 3, [](int x, int, int c) { return (x + c) / 52.0f; });
    OIIO::ImageBuf out = encode(img, "lin_rec709", p);
    for (int x = 0; x < 50; ++x)
        for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(px(out, x, 0, c), std::pow((x + c) / 52.0, 1 / 2.2), 2e-6);
}

TEST(Display, FiniteInputGivesFiniteOutput)
{
    OIIO::ImageBuf img = make_image(6, 1, 3, [](int x, int, int c) {
        const float v[6] = {FLT_MAX, -FLT_MAX, 1e-42f, 0.0f, -1e30f, 3e38f};
        return v[(x + c) % 6];
    });
    for (const char* cs : {"CIE-XYZ-D65", "ACES2065-1", "lin_rec709"})
        for (Gamut g : {Gamut::Scale, Gamut::Clip, Gamut::None})
            for (const char* d : {"sRGB", "Rec.2100-PQ", "Rec.2100-HLG", "P3-D65"}) {
                DisplayParams p;
                p.display = d;
                p.gamut = g;
                OIIO::ImageBuf out = encode(img, cs, p);
                for (int x = 0; x < 6; ++x)
                    for (int c = 0; c < 3; ++c)
                        ASSERT_TRUE(std::isfinite(px(out, x, 0, c))) << cs << " " << d;
            }
}

TEST(Display, AlphaAndThreadsUntouched)
{
    OIIO::ImageBuf img = make_image(97, 41, 4, [](int x, int y, int c) {
        return c == 3 ? hash01(y, x, 9) : 3.0f * hash01(x, y, c);
    });
    OIIO::ImageBuf one = encode(img, "lin_rec709", {}, 1);
    OIIO::ImageBuf two = encode(img, "lin_rec709", {}, 2);
    for (int y = 0; y < 41; ++y)
        for (int x = 0; x < 97; ++x) {
            ASSERT_EQ(px(one, x, y, 3), px(img, x, y, 3));
            for (int c = 0; c < 4; ++c)
                ASSERT_EQ(px(one, x, y, c), px(two, x, y, c));
        }
}

TEST(Display, UnknownNamesAreErrors)
{
    OIIO::ImageBuf img = one_pixel(1, 1, 1), out;
    DisplayParams p;
    p.display = "Nope";
    EXPECT_FALSE(display_encode(out, img, test_config(), "lin_rec709", p));
    std::string err = out.geterror();
    EXPECT_EQ(err.rfind("display_encode: ", 0), 0u) << err;
    EXPECT_NE(err.find("unknown display 'Nope'"), std::string::npos) << err;
    EXPECT_NE(err.find("Rec.2100-PQ"), std::string::npos) << err;
    p.display = "sRGB";
    p.view = "Fancy";
    EXPECT_FALSE(display_encode(out, img, test_config(), "lin_rec709", p));
    EXPECT_NE(out.geterror().find("Fancy"), std::string::npos);
    p.view = "Standard";
    EXPECT_FALSE(display_encode(out, img, test_config(), "not_a_space", p));
    err = out.geterror();
    EXPECT_NE(err.find("not_a_space"), std::string::npos) << err;
    // Not float: refused before any pixel is read.
    OIIO::ImageBuf half(OIIO::ImageSpec(2, 2, 3, OIIO::TypeHalf));
    EXPECT_FALSE(display_encode(out, half, test_config(), "lin_rec709", {}));
    EXPECT_NE(out.geterror().find("float"), std::string::npos) << out.geterror();
}

// A pipeline kept between calls (hdrgamma's, from frame to frame) gives
// every frame the pixels of one built for it alone: it is built again when
// the colour space, any parameter or the config changes, and after a failed
// build, and used as it is only for the inputs it was built for.
TEST(Display, ReusedPipelineIsTheOneBuiltForEachFrame)
{
    OIIO::ImageBuf img = make_image(37, 11, 3, [](int x, int y, int c) {
        return 4.0f * hash01(x, y, c) - 0.5f;
    });
    OIIO::ImageBuf lum = make_image(37, 11, 1, [](int x, int y, int) { return 3.0f * hash01(y, x, 5); });
    lum.specmod().channelnames = {"Y"};
    DisplayParams srgb, pq, pq1000, exact, clip;
    pq.display = pq1000.display = "Rec.2100-PQ";
    pq1000.peak_nits = 1000;
    exact.tabulate = false;
    clip.gamut = Gamut::Clip;
    struct Step {
        const OIIO::ImageBuf* image;
        std::string cs;
        DisplayParams p;
    };
    const Step steps[] = {
        {&img, "lin_rec709", srgb},   {&img, "lin_rec709", srgb}, {&img, "ACES2065-1", srgb},
        {&img, "ACES2065-1", pq},     {&img, "ACES2065-1", pq1000}, {&img, "ACES2065-1", exact},
        {&img, "ACES2065-1", clip},   {&lum, "lin_rec709", srgb}, {&img, "lin_rec709", srgb},
        {&img, "CIE-XYZ-D65", srgb},
    };
    DisplayPipeline kept;
    for (size_t i = 0; i < std::size(steps); ++i) {
        const Step& s = steps[i];
        OIIO::ImageBuf out, want;
        ASSERT_TRUE(display_encode(out, *s.image, test_config(), s.cs, s.p, {}, 0, nullptr, &kept))
            << i << ": " << out.geterror();
        EXPECT_TRUE(kept.built_for(test_config(), s.cs, s.p)) << i;
        ASSERT_TRUE(display_encode(want, *s.image, test_config(), s.cs, s.p)) << want.geterror();
        expect_same_pixels(out, want);
        EXPECT_EQ(out.spec().get_string_attribute("oiio:ColorSpace"),
                  want.spec().get_string_attribute("oiio:ColorSpace"))
            << i;
    }
    // A failed build leaves nothing to reuse, and the next call builds.
    DisplayParams bad;
    bad.display = "Nope";
    OIIO::ImageBuf out, want;
    EXPECT_FALSE(display_encode(out, img, test_config(), "lin_rec709", bad, {}, 0, nullptr, &kept));
    EXPECT_FALSE(kept.built_for(test_config(), "CIE-XYZ-D65", srgb));
    ASSERT_TRUE(display_encode(out, img, test_config(), "CIE-XYZ-D65", srgb, {}, 0, nullptr, &kept));
    ASSERT_TRUE(display_encode(want, img, test_config(), "CIE-XYZ-D65", srgb));
    expect_same_pixels(out, want);
    // Another config (the same file loaded again is another config object).
    ColorConfig other;
    std::string err;
    ASSERT_TRUE(other.load(test_config().path(), err)) << err;
    EXPECT_FALSE(kept.built_for(other, "CIE-XYZ-D65", srgb));
}

// A luminance image (channels.h) is the grey R = G = B = Y through the same
// pipeline: three channels, or one with p.grey; its alpha and data after.
TEST(Display, LuminanceIsEncodedAsGrey)
{
    auto f = [](int x, int y, int c) { return c == 0 ? 0.05f * (x + 3 * y) : c == 1 ? 0.5f : 7.0f; };
    OIIO::ImageBuf y = make_image(8, 4, 3, f);
    y.specmod().channelnames = {"Y", "A", "Z"};
    y.specmod().alpha_channel = 1;
    OIIO::ImageBuf rgb = make_image(8, 4, 5, [&](int x, int yy, int c) {
        return c < 3 ? f(x, yy, 0) : f(x, yy, c - 2);
    });
    rgb.specmod().channelnames = {"R", "G", "B", "A", "Z"};
    rgb.specmod().alpha_channel = 3;
    DisplayParams p;
    OIIO::ImageBuf out, want;
    ASSERT_TRUE(display_encode(out, y, test_config(), "lin_rec709", p)) << out.geterror();
    ASSERT_TRUE(display_encode(want, rgb, test_config(), "lin_rec709", p)) << want.geterror();
    ASSERT_EQ(out.nchannels(), 5);
    EXPECT_EQ(out.spec().channelnames, rgb.spec().channelnames);
    EXPECT_EQ(out.spec().alpha_channel, 3);
    expect_same_pixels(out, want);
    p.grey = true;
    ASSERT_TRUE(display_encode(out, y, test_config(), "lin_rec709", p)) << out.geterror();
    ASSERT_EQ(out.nchannels(), 3);
    EXPECT_EQ(out.spec().channelnames, y.spec().channelnames);
    EXPECT_EQ(out.spec().alpha_channel, 1);
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 8; ++i) {
            EXPECT_EQ(px(out, i, j, 0), px(want, i, j, 1));
            // Grey stays grey to the 1.4e-4 at which pbrt's Rec.709 matrix
            // meets the builtin sRGB display's own (README, "Measured").
            EXPECT_NEAR(px(want, i, j, 0), px(want, i, j, 1), 2e-4);
            EXPECT_NEAR(px(want, i, j, 2), px(want, i, j, 1), 2e-4);
            EXPECT_EQ(px(out, i, j, 1), 0.5f);  // alpha and data untouched
            EXPECT_EQ(px(out, i, j, 2), 7.0f);
        }
}

namespace {

const ColorConfig& shipped(const std::string& name)
{
    static std::map<std::string, ColorConfig> loaded;
    auto [it, fresh] = loaded.try_emplace(name);
    if (fresh) {
        std::string err;
        const std::string path = name == "config" ? std::string(HDRFILM_TEST_CONFIG)
            : OIIO::Filesystem::parent_path(HDRFILM_TEST_CONFIG) + "/aces/" + name + ".ocio";
        EXPECT_TRUE(it->second.load(path, err)) << err;
    }
    return it->second;
}

const char* const kShipped[] = {"config", "cg-config-v1.0.0_aces-v1.3_ocio-v2.1",
                                "studio-config-v1.0.0_aces-v1.3_ocio-v2.1"};

}  // namespace

TEST(Display, EveryDisplayOfTheShippedConfigsFactors)
{
    int n = 0;
    for (const char* name : kShipped) {
        auto cfg = shipped(name).config();
        for (int d = 0; d < cfg->getNumDisplays(); ++d) {
            const char* display = cfg->getDisplay(d);
            for (int v = 0; v < cfg->getNumViews(display); ++v) {
                std::string cs = cfg->getDisplayViewColorSpaceName(display, cfg->getView(display, v));
                if (cs == OCIO::OCIO_VIEW_USE_DISPLAY_NAME)
                    cs = display;
                if (cfg->getColorSpace(cs.c_str())->isData())
                    continue;
                DisplayFactors f;
                std::string err;
                ASSERT_TRUE(factor_display(shipped(name), cs, f, err)) << name << ": " << err;
                EXPECT_LE(f.error, kFactorTolerance) << name << " " << cs;
                // The factors hold: decode = M^-1 * linear, and M M^-1 = I.
                for (int i = 0; i < 3; ++i)
                    for (int j = 0; j < 3; ++j) {
                        double s = 0;
                        for (int k = 0; k < 3; ++k)
                            s += f.to_linear[3 * i + k] * f.from_linear[3 * k + j];
                        EXPECT_NEAR(s, i == j, 1e-9);
                    }
                std::printf("%-42s %-28s error %.2g  separable %.2g  code 1 = %g\n", name,
                            cs.c_str(), f.error, f.separable_error, f.code_one);
                ++n;
            }
        }
    }
    EXPECT_EQ(n, 7 + 10 + 30);  // the views whose colour space is not data
}

TEST(Display, FactoredPrimariesAndWhiteAgainstTheStandards)
{
    // Rec.709 RGB -> XYZ from its primaries and D65 (ITU-R BT.709).
    const double rec709[9] = {0.4123908, 0.3575843, 0.1804808, 0.2126390, 0.7151687,
                              0.0721923, 0.0193308, 0.1191948, 0.9505322};
    // Rec.2020 (ITU-R BT.2020).
    const double rec2020[9] = {0.6369580, 0.1446169, 0.1688810, 0.2627002, 0.6779981,
                               0.0593017, 0.0000000, 0.0280727, 1.0609851};
    struct Case { const char* config; const char* cs; const double* m; double code_one; };
    const Case cases[] = {
        {kShipped[1], "sRGB - Display", rec709, 1},
        {kShipped[1], "Rec.1886 Rec.709 - Display", rec709, 1},
        {kShipped[1], "Rec.2100-PQ - Display", rec2020, 100},  // 10000 nits / 100
        {kShipped[2], "Rec.2100-HLG - Display", rec2020, 10},  // 1000 nits / 100
        {kShipped[0], "sRGB - Display", rec709, 1},
        {kShipped[0], "Rec.2100-PQ - Display", rec2020, 100},
    };
    for (const Case& c : cases) {
        DisplayFactors f;
        std::string err;
        ASSERT_TRUE(factor_display(shipped(c.config), c.cs, f, err)) << err;
        for (int i = 0; i < 9; ++i)
            EXPECT_NEAR(f.from_linear[i], c.m[i], 2e-4) << c.config << " " << c.cs << " " << i;
        EXPECT_NEAR(f.code_one, c.code_one, 1e-3 * c.code_one) << c.cs;
    }
    // PQ is a curve per channel; HLG's OOTF is a common gain, so it is not.
    DisplayFactors pq, hlg;
    std::string err;
    ASSERT_TRUE(factor_display(shipped(kShipped[1]), "Rec.2100-PQ - Display", pq, err));
    ASSERT_TRUE(factor_display(shipped(kShipped[2]), "Rec.2100-HLG - Display", hlg, err));
    EXPECT_LT(pq.separable_error, 1e-3);
    EXPECT_GT(hlg.separable_error, 0.1);
}

TEST(Display, NotAMatrixAndCurvesIsRefused)
{
    // A display colour space whose channels mix after the curve: decoded
    // red ramps leave their axis.
    const std::string path = OIIO::Filesystem::temp_directory_path() + "/hdrfilm-mixed.ocio";
    {
        std::ifstream in(HDRFILM_TEST_CONFIG);
        std::ofstream out(path);
        out << in.rdbuf() << R"(
  - !<ColorSpace>
    name: mixed
    family: Display
    encoding: sdr-video
    from_scene_reference: !<GroupTransform>
      children:
        - !<ExponentTransform> {value: [2.2, 1.8, 1, 1], direction: inverse}
        - !<MatrixTransform> {matrix: [1, 0.2, 0, 0, 0, 1, 0, 0, 0, 0.3, 1, 0, 0, 0, 0, 1]}
)";
    }
    ColorConfig cfg;
    std::string err;
    ASSERT_TRUE(cfg.load(path, err)) << err;
    DisplayFactors f;
    EXPECT_FALSE(factor_display(cfg, "mixed", f, err));
    EXPECT_NE(err.find("'mixed' is not a 3x3 matrix of CIE-XYZ-D65 and a curve per channel"),
              std::string::npos)
        << err;
    EXPECT_GT(f.error, kFactorTolerance);
    OIIO::Filesystem::remove(path);
}

TEST(Display, AcesDefaultsAndViewsAsOCIODefinesThem)
{
    const ColorConfig& cg = shipped(kShipped[1]);
    DisplayPipeline pipe;
    std::string err;
    ASSERT_TRUE(pipe.build(cg, "ACEScg", {}, err)) << err;
    EXPECT_EQ(pipe.display(), "sRGB - Display");
    EXPECT_EQ(pipe.view(), "ACES 1.0 - SDR Video");
    EXPECT_EQ(pipe.output_colorspace(), "sRGB - Display");
    EXPECT_EQ(pipe.warning(), "");
    // --gamut none: the single OCIO display/view transform, to the bit.
    auto dvt = OCIO::DisplayViewTransform::Create();
    dvt->setSrc("ACEScg");
    dvt->setDisplay("sRGB - Display");
    dvt->setView("ACES 1.0 - SDR Video");
    auto single = cg.config()->getProcessor(dvt)->getDefaultCPUProcessor();
    OIIO::ImageBuf img = make_image(32, 8, 3, [](int x, int y, int c) {
        return 8.0f * hash01(x, y, c) * hash01(y, x, c);  // HDR, partly saturated
    });
    DisplayParams none;
    none.gamut = Gamut::None;
    OIIO::ImageBuf a, b;
    ASSERT_TRUE(display_encode(a, img, cg, "ACEScg", none));
    ASSERT_TRUE(display_encode(b, img, cg, "ACEScg", {}));
    int outside = 0;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 32; ++x) {
            float rgb[3] = {px(img, x, y, 0), px(img, x, y, 1), px(img, x, y, 2)};
            single->applyRGB(rgb);
            bool inside = true;
            for (int c = 0; c < 3; ++c) {
                ASSERT_EQ(px(a, x, y, c), rgb[c]);
                inside &= rgb[c] >= 0 && rgb[c] <= 1;
                // The default: in [0,1], and OCIO's where OCIO's is.
                ASSERT_GE(px(b, x, y, c), 0.0f);
                ASSERT_LE(px(b, x, y, c), 1.0f);
            }
            outside += !inside;
            for (int c = 0; c < 3 && inside; ++c)
                ASSERT_NEAR(px(b, x, y, c), rgb[c], 1e-4);
        }
    EXPECT_GT(outside, 0);  // the test reaches pbrt's rule
    // A tone-mapping view sets the luminance: --peak-nits is ignored, with
    // a warning.
    DisplayParams hdr;
    hdr.display = "Rec.2100-PQ - Display";
    hdr.peak_nits = 1000;
    ASSERT_TRUE(pipe.build(cg, "ACEScg", hdr, err)) << err;
    EXPECT_NE(pipe.warning().find("--peak-nits is ignored"), std::string::npos) << pipe.warning();
}

namespace {

// Colours that test a curve table (curve_table.h) against OCIO: channels
// log-uniform over 2^-20 .. 2^6, a tenth negative, some exactly 0, dark
// channels beside bright ones (where the matrix's small off-diagonal terms
// count), and values outside the table's range (2^-32 .. 2^32).
OIIO::ImageBuf curve_probe()
{
    return make_image(64, 64, 3, [](int x, int y, int c) {
        const float u = hash01(x, y, c), s = hash01(y, x, c + 7);
        if (y == 0)  // outside the table's range, and its edges
            return float(std::array<double, 8>{0.0, 1e-12, -1e-11, 0x1p-32, 0x1p32, 1e12, -1e13, 0x1p-33}[size_t(x + c) % 8]);
        if (y == 1)  // dark beside bright
            return c == x % 3 ? 1e-3f * (1 + u) : 10.0f * (1 + u);
        if (s < 0.05f)
            return 0.0f;
        return (s < 0.15f ? -1.0f : 1.0f) * std::exp2(-20.0f + 26.0f * u);
    });
}

}  // namespace

TEST(Display, CurveTableIsOCIOWithinItsTolerance)
{
    // Every display/view of the shipped configs, with the gamut rule and
    // without: the tabulated encoding against OCIO's processor.
    const OIIO::ImageBuf img = curve_probe();
    int pairs = 0, tabulated = 0;
    double worst = 0;
    for (const char* name : kShipped) {
        const ColorConfig& cc = shipped(name);
        auto cfg = cc.config();
        const std::string src = std::string(name) == "config" ? "lin_rec709" : "ACEScg";
        for (int d = 0; d < cfg->getNumDisplays(); ++d) {
            const char* display = cfg->getDisplay(d);
            for (int v = 0; v < cfg->getNumViews(display); ++v)
                for (Gamut g : {Gamut::Scale, Gamut::None}) {
                    DisplayParams p;
                    p.display = display, p.view = cfg->getView(display, v), p.gamut = g;
                    DisplayParams plain = p;
                    plain.tabulate = false;
                    DisplayPipeline a, b;
                    std::string err;
                    ASSERT_TRUE(a.build(cc, src, p, err)) << err;
                    ASSERT_TRUE(b.build(cc, src, plain, err)) << err;
                    EXPECT_FALSE(b.tabulated());
                    ++pairs;
                    if (!a.tabulated())
                        continue;
                    ++tabulated;
                    EXPECT_LE(a.table_error(), CurveTable::kTolerance);
                    OIIO::ImageBuf ta = img, tb = img;  // (copies)
                    a.apply_rows(static_cast<float*>(ta.localpixels()), 64, 64, 3);
                    b.apply_rows(static_cast<float*>(tb.localpixels()), 64, 64, 3);
                    for (int y = 0; y < 64; ++y)
                        for (int x = 0; x < 64; ++x)
                            for (int c = 0; c < 3; ++c) {
                                const double want = px(tb, x, y, c), got = px(ta, x, y, c);
                                const double e = std::abs(got - want) / std::max(1.0, std::abs(want));
                                worst = std::max(worst, e);
                                ASSERT_LE(e, CurveTable::kTolerance)
                                    << name << " '" << display << "' '" << p.view << "' at " << x << "," << y
                                    << " channel " << c << ": " << got << " against OCIO's " << want;
                            }
                }
        }
    }
    std::printf("%d of %d display/view/gamut pipelines tabulated; largest difference %.2g\n", tabulated,
                pairs, worst);
    // sRGB, Rec.1886, gamma 2.2, P3 and PQ encode as a matrix and curves
    // in all three configs (63 of the 136 here; not the Raw views, nor
    // HLG, whose OOTF mixes the channels, nor a tone-mapping view's whole
    // transform under --gamut none): a table never used would test nothing.
    EXPECT_GE(tabulated, 60);
}

TEST(Display, CurveTableOnlyForAMatrixThenCurves)
{
    auto cfg = test_config().config();
    auto build = [&](const OCIO::ConstTransformRcPtr& t) {
        auto whole = cfg->getProcessor(t)->getDefaultCPUProcessor();
        CurveTable table;
        return table.build(cfg, t, OCIO::OPTIMIZATION_DEFAULT, whole);
    };
    auto gamma = [] {
        auto e = OCIO::ExponentTransform::Create();
        const double v[4] = {2.2, 2.2, 2.2, 1};
        e->setValue(v);
        e->setDirection(OCIO::TRANSFORM_DIR_INVERSE);
        return e;
    };
    auto mix = [] {
        const double m[16] = {0.8, 0.1, 0.1, 0, 0.2, 0.7, 0.1, 0, 0.1, 0.1, 0.8, 0, 0, 0, 0, 1};
        auto t = OCIO::MatrixTransform::Create();
        t->setMatrix(m);
        return t;
    };
    auto group = [](std::initializer_list<OCIO::TransformRcPtr> ts) {
        auto g = OCIO::GroupTransform::Create();
        for (const auto& t : ts)
            g->appendTransform(t);
        return g;
    };
    EXPECT_TRUE(build(gamma()));                    // curves alone
    EXPECT_TRUE(build(group({mix(), gamma()})));    // a matrix, then curves
    EXPECT_FALSE(build(group({gamma(), mix()})));   // a matrix after the curves
    EXPECT_FALSE(build(mix()));                     // a matrix alone: OCIO's
    auto cdl = OCIO::CDLTransform::Create();        // saturation mixes channels
    cdl->setSat(0.5);
    EXPECT_FALSE(build(group({gamma(), cdl})));
    auto log = OCIO::LogTransform::Create();        // not finite for x <= 0
    EXPECT_FALSE(build(log));
}
