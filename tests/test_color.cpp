// The colour config (lib/color.cpp): names, roles and luminance weights.
#include "hdrfilm/color.h"
#include "util.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>

using namespace hdrfilm;
using namespace hdrfilm_test;
namespace Strutil = OIIO::Strutil;

TEST(Color, LuminanceWeightsFromTheConfig)
{
    float w[3];
    std::string err;
    ASSERT_TRUE(test_config().luminance_weights("lin_rec709", w, err)) << err;
    EXPECT_NEAR(w[0], 0.212671f, 1e-6);
    EXPECT_NEAR(w[1], 0.715160f, 1e-6);
    EXPECT_NEAR(w[2], 0.072169f, 1e-6);
    ASSERT_TRUE(test_config().luminance_weights("CIE-XYZ-D65", w, err)) << err;
    EXPECT_NEAR(w[0], 0.0f, 1e-7);
    EXPECT_NEAR(w[1], 1.0f, 1e-7);
    EXPECT_NEAR(w[2], 0.0f, 1e-7);
    for (const char* cs : {"lin_rec2020", "lin_p3d65", "ACEScg", "ACES2065-1"}) {
        ASSERT_TRUE(test_config().luminance_weights(cs, w, err)) << err;
        EXPECT_NEAR(w[0] + w[1] + w[2], 1.0f, 1e-4) << cs;  // D65 white has Y = 1
    }
    EXPECT_EQ(test_config().find("linear"), "lin_rec709");
    EXPECT_EQ(test_config().find("scene_linear"), "lin_rec709");
    EXPECT_EQ(test_config().find("nope"), "");
}

namespace {

// The ACES configs shipped beside hdrfilm's (ocio/aces/).
std::string aces_path(const char* name)
{
    return OIIO::Filesystem::parent_path(HDRFILM_TEST_CONFIG) + "/aces/" + name + ".ocio";
}

const ColorConfig& aces(const char* name)
{
    static std::map<std::string, ColorConfig> loaded;
    auto [it, fresh] = loaded.try_emplace(name);
    if (fresh) {
        std::string err;
        EXPECT_TRUE(it->second.load(aces_path(name), err)) << err;
    }
    return it->second;
}

constexpr const char* kCg = "cg-config-v1.0.0_aces-v1.3_ocio-v2.1";
constexpr const char* kStudio = "studio-config-v1.0.0_aces-v1.3_ocio-v2.1";

}  // namespace

TEST(Color, BuiltinNamesMapToTheShippedCopies)
{
    std::string path, err;
    const std::string dir = "/ocio/aces/";
    ASSERT_TRUE(resolve_config("ocio://default", path, err)) << err;
    EXPECT_TRUE(Strutil::ends_with(path, dir + kCg + ".ocio")) << path;
    ASSERT_TRUE(resolve_config(std::string("ocio://") + kCg, path, err)) << err;
    EXPECT_TRUE(Strutil::ends_with(path, dir + kCg + ".ocio")) << path;
    ASSERT_TRUE(resolve_config(std::string("ocio://") + kStudio, path, err)) << err;
    EXPECT_TRUE(Strutil::ends_with(path, dir + kStudio + ".ocio")) << path;
    ASSERT_TRUE(resolve_config("some/dir/config.ocio", path, err));
    EXPECT_EQ(path, "some/dir/config.ocio");
    EXPECT_FALSE(resolve_config("ocio://cg-config-latest", path, err));
    EXPECT_EQ(err, std::string("unknown built-in colour config (known: ocio://default, ocio://")
                       + kCg + ", ocio://" + kStudio + ")");
    EXPECT_EQ(builtin_configs().size(), 3u);
}

TEST(Color, AcesConfigsByNameAliasAndRole)
{
    for (const char* name : {kCg, kStudio}) {
        const ColorConfig& c = aces(name);
        EXPECT_EQ(c.find("scene_linear"), "ACEScg") << name;
        EXPECT_EQ(c.find("lin_ap1"), "ACEScg") << name;
        EXPECT_EQ(c.find("acescg"), "ACEScg") << name;  // case-insensitive
        EXPECT_EQ(c.find("compositing_log"), "ACEScct") << name;
        EXPECT_EQ(c.find("lin_rec709"), "Linear Rec.709 (sRGB)") << name;
        std::string err;
        EXPECT_EQ(c.xyz(err), "CIE-XYZ-D65") << name << err;
    }
    std::string err;
    EXPECT_EQ(test_config().xyz(err), "CIE-XYZ-D65") << err;
}

TEST(Color, AcesLuminanceWeightsAgainstThePrimaries)
{
    // Rec.709's Y row from its primaries and D65 (ITU-R BT.709): the CG
    // config's Linear Rec.709 (sRGB) through its CIE-XYZ-D65.
    float w[3];
    std::string err;
    ASSERT_TRUE(aces(kCg).luminance_weights("lin_rec709", w, err)) << err;
    EXPECT_NEAR(w[0], 0.212639f, 1e-4);
    EXPECT_NEAR(w[1], 0.715169f, 1e-4);
    EXPECT_NEAR(w[2], 0.072192f, 1e-4);
    // ACEScg (AP1): the same in both ACES configs and in hdrfilm's, and
    // its D65 white has Y = 1.
    float cg[3], studio[3], ours[3];
    ASSERT_TRUE(aces(kCg).luminance_weights("ACEScg", cg, err)) << err;
    ASSERT_TRUE(aces(kStudio).luminance_weights("ACEScg", studio, err)) << err;
    ASSERT_TRUE(test_config().luminance_weights("ACEScg", ours, err)) << err;
    for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(cg[c], studio[c]);
        EXPECT_NEAR(cg[c], ours[c], 2e-3) << c;
    }
    EXPECT_NEAR(cg[0] + cg[1] + cg[2], 1.0f, 1e-4);
}

TEST(Color, NoXYZIsAnErrorNamingWhatIsMissing)
{
    const std::string path = OIIO::Filesystem::temp_directory_path() + "/hdrfilm-noxyz.ocio";
    {
        std::ofstream f(path);
        OCIO::Config::CreateRaw()->serialize(f);  // one space, "raw", no roles
    }
    ColorConfig c;
    std::string err;
    ASSERT_TRUE(c.load(path, err)) << err;
    float w[3];
    EXPECT_FALSE(c.luminance_weights("raw", w, err));
    EXPECT_NE(err.find("no CIE XYZ D65 space (no role cie_xyz_d65_interchange, no colour space "
                       "CIE-XYZ-D65, no role XYZ)"),
              std::string::npos)
        << err;
    OIIO::Filesystem::remove(path);
}

TEST(Color, OcioLogSilentUnlessVerboseThenOnce)
{
    ColorConfig c;
    std::string err;
    route_ocio_log("t", false);
    testing::internal::CaptureStderr();
    ASSERT_TRUE(c.load(aces_path(kCg), err)) << err;
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");

    route_ocio_log("t", true);
    testing::internal::CaptureStderr();
    ASSERT_TRUE(c.load(aces_path(kCg), err)) << err;
    ASSERT_TRUE(c.load(aces_path(kCg), err)) << err;
    const std::string out = testing::internal::GetCapturedStderr();
    route_ocio_log("t", false);
    // The CG config lists as inactive four display spaces only the studio
    // config has, and OCIO warns seven times a load (some names twice):
    // one line each, once although loaded twice.
    std::vector<std::string> lines = Strutil::splits(Strutil::strip(out), "\n");
    EXPECT_EQ(lines.size(), 4u) << out;
    for (const char* cs : {"Rec.1886 Rec.2020 - Display", "Rec.2100-HLG - Display",
                           "P3-D60 - Display", "P3-DCI - Display"})
        EXPECT_NE(out.find(std::string("t: OCIO: Inactive '") + cs + "' is neither"),
                  std::string::npos) << cs;
    for (const auto& l : lines)
        EXPECT_TRUE(Strutil::starts_with(l, "t: OCIO: Inactive '")) << l;
}

TEST(Color, InfoListsSpacesRolesDisplaysViews)
{
    char* buf = nullptr;
    size_t len = 0;
    std::FILE* f = open_memstream(&buf, &len);
    aces(kCg).print_info(f);
    std::fclose(f);
    const std::string info(buf, len);
    std::free(buf);
    EXPECT_NE(info.find("config: " + aces_path(kCg) + "\n"), std::string::npos) << info;
    EXPECT_NE(info.find("\nprofile: 2.1\n"), std::string::npos) << info;
    EXPECT_NE(info.find("\n  ACEScg  (aliases: ACES - ACEScg, lin_ap1)  [roles: scene_linear]\n"),
              std::string::npos)
        << info;
    EXPECT_NE(info.find("\n  sRGB - Display\n    ACES 1.0 - SDR Video  (view transform ACES 1.0 - SDR Video, "
                        "colour space sRGB - Display)\n"),
              std::string::npos)
        << info;
}
