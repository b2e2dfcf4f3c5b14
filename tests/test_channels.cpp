// channels.h: which channels are colour, alpha and data, and the working
// order the algorithms see.
#include "hdrfilm/channels.h"
#include "util.h"

#include <OpenImageIO/imagebufalgo.h>

#include <gtest/gtest.h>

using namespace hdrfilm;
using namespace hdrfilm_test;

namespace {

OIIO::ImageSpec spec_of(const std::vector<std::string>& names)
{
    OIIO::ImageSpec s(4, 2, int(names.size()), OIIO::TypeFloat);
    s.channelnames = names;
    return s;
}

ChannelRoles roles_of(const std::vector<std::string>& names, const std::string& layer = "")
{
    ChannelRoles r;
    std::string err;
    EXPECT_TRUE(channel_roles(spec_of(names), layer, r, err)) << err;
    return r;
}

std::vector<std::string> names_of(const OIIO::ImageBuf& img) { return img.spec().channelnames; }

}  // namespace

TEST(Channels, ColourAlphaAndDataByName)
{
    ChannelRoles r = roles_of({"R", "G", "B", "A", "Z", "diffuse.R", "diffuse.G", "diffuse.B"});
    EXPECT_EQ(r.colour, (std::vector<int>{0, 1, 2}));
    EXPECT_EQ(r.alpha, 3);
    EXPECT_EQ(r.data, (std::vector<int>{4, 5, 6, 7}));
    // Case-insensitive, in any order.
    r = roles_of({"z", "b", "a", "g", "r"});
    EXPECT_EQ(r.colour, (std::vector<int>{4, 3, 1}));
    EXPECT_EQ(r.alpha, 2);
    EXPECT_EQ(r.data, (std::vector<int>{0}));
    // A layer: its R, G, B and A; everything else is data.
    r = roles_of({"R", "G", "B", "A", "diffuse.B", "diffuse.G", "diffuse.R", "diffuse.A"}, "diffuse");
    EXPECT_EQ(r.colour, (std::vector<int>{6, 5, 4}));
    EXPECT_EQ(r.alpha, 7);
    EXPECT_EQ(r.data, (std::vector<int>{0, 1, 2, 3}));
    r = roles_of({"R", "G", "B", "A", "diffuse.R", "diffuse.G", "diffuse.B"}, "diffuse");
    EXPECT_EQ(r.alpha, -1);  // the unprefixed A is not the layer's
    EXPECT_EQ(r.data, (std::vector<int>{0, 1, 2, 3}));
    // XYZ images are colour, not luminance and data.
    r = roles_of({"X", "Y", "Z"});
    EXPECT_EQ(r.colour, (std::vector<int>{0, 1, 2}));
    EXPECT_TRUE(r.data.empty());
}

TEST(Channels, LuminanceImages)
{
    ChannelRoles r = roles_of({"Y"});
    EXPECT_TRUE(r.luminance());
    r = roles_of({"Z", "A", "y"});
    EXPECT_EQ(r.colour, (std::vector<int>{2}));
    EXPECT_EQ(r.alpha, 1);
    EXPECT_EQ(r.data, (std::vector<int>{0}));
    r = roles_of({"L"});  // the only channel of a one-channel image
    EXPECT_EQ(r.colour, (std::vector<int>{0}));
    r = roles_of({"R", "G", "B", "fog.Y"}, "fog");
    EXPECT_EQ(r.colour, (std::vector<int>{3}));
    EXPECT_EQ(r.data, (std::vector<int>{0, 1, 2}));
}

TEST(Channels, NoColourIsAnErrorNamingTheChannels)
{
    ChannelRoles r;
    std::string err;
    EXPECT_FALSE(channel_roles(spec_of({"Z"}), "", r, err));
    EXPECT_EQ(err, "no colour channels (R, G, B or Y): it has Z");
    EXPECT_FALSE(channel_roles(spec_of({"A"}), "", r, err));
    EXPECT_FALSE(channel_roles(spec_of({"R", "G", "Z"}), "", r, err));
    EXPECT_EQ(err, "no colour channels (R, G, B or Y): it has R, G, Z");
    EXPECT_FALSE(channel_roles(spec_of({"Z", "diffuse.R", "diffuse.G", "diffuse.B", "spec.R"}), "", r, err));
    EXPECT_NE(err.find("--layer NAME picks one of its layers: diffuse, spec"), std::string::npos) << err;
    EXPECT_FALSE(channel_roles(spec_of({"R", "G", "B"}), "diffuse", r, err));
    EXPECT_EQ(err, "no layer 'diffuse' with colour channels (diffuse.R, diffuse.G, diffuse.B or "
                   "diffuse.Y): it has R, G, B");
}

TEST(Channels, WorkingOrderAndBack)
{
    // Each pixel's channel c holds c, so the order can be read off the pixels.
    OIIO::ImageBuf img = make_image(4, 2, 6, [](int, int, int c) { return float(c); });
    img.specmod().channelnames = {"Z", "diffuse.B", "R", "diffuse.G", "diffuse.R", "A"};
    img.specmod().alpha_channel = 5;
    const OIIO::ImageSpec original = img.spec();
    ChannelRoles r;
    std::string err;
    ASSERT_TRUE(channel_roles(original, "diffuse", r, err)) << err;
    EXPECT_TRUE(to_working(img, r));
    EXPECT_EQ(names_of(img), (std::vector<std::string>{"diffuse.R", "diffuse.G", "diffuse.B", "Z", "R", "A"}));
    EXPECT_EQ(px(img, 1, 1, 0), 4.0f);
    EXPECT_EQ(px(img, 1, 1, 2), 1.0f);
    EXPECT_EQ(img.spec().alpha_channel, -1);  // the layer has no alpha
    EXPECT_EQ(colour_channels(img.spec()), 3);
    EXPECT_EQ(display_channels(img.spec()), 3);
    from_working(img, original, r);
    EXPECT_EQ(names_of(img), original.channelnames);
    EXPECT_EQ(img.spec().alpha_channel, 5);
    for (int c = 0; c < 6; ++c)
        EXPECT_EQ(px(img, 3, 0, c), float(c));
}

TEST(Channels, OrdinaryImagesAreNotReordered)
{
    for (int n : {1, 3, 4}) {
        OIIO::ImageBuf img = make_image(4, 2, n, [](int, int, int c) { return float(c); });
        const void* pixels = img.localpixels();
        ChannelRoles r;
        std::string err;
        ASSERT_TRUE(channel_roles(img.spec(), "", r, err)) << err;
        EXPECT_FALSE(to_working(img, r));
        EXPECT_EQ(display_channels(img.spec()), n);
        from_working(img, img.spec(), r);
        EXPECT_EQ(img.localpixels(), pixels);  // not copied
    }
}

TEST(Channels, LuminanceMadeColourGoesWhereItWas)
{
    // hdrgamma makes Y into R, G, B: they take Y's place.
    OIIO::ImageBuf img = make_image(2, 2, 3, [](int, int, int c) { return float(c); });
    img.specmod().channelnames = {"Z", "Y", "A"};
    img.specmod().alpha_channel = 2;
    const OIIO::ImageSpec original = img.spec();
    ChannelRoles r;
    std::string err;
    ASSERT_TRUE(channel_roles(original, "", r, err));
    to_working(img, r);
    EXPECT_EQ(names_of(img), (std::vector<std::string>{"Y", "A", "Z"}));
    EXPECT_EQ(colour_channels(img.spec()), 1);
    EXPECT_EQ(display_channels(img.spec()), 2);
    OIIO::ImageBuf rgb;
    OIIO::ImageBufAlgo::channels(rgb, img, 5, {0, 0, 0, 1, 2}, {}, {"R", "G", "B", "A", "Z"});
    from_working(rgb, original, r);
    EXPECT_EQ(names_of(rgb), (std::vector<std::string>{"Z", "R", "G", "B", "A"}));
    EXPECT_EQ(rgb.spec().alpha_channel, 4);
    EXPECT_EQ(px(rgb, 0, 0, 0), 0.0f);  // Z
    EXPECT_EQ(px(rgb, 0, 0, 3), 1.0f);  // B, from Y
    EXPECT_EQ(px(rgb, 0, 0, 4), 2.0f);  // A
}

TEST(Channels, DisplayFormatsKeepColourAndAlpha)
{
    EXPECT_TRUE(holds_data_channels("exr", OIIO::TypeUnknown, false));
    EXPECT_TRUE(holds_data_channels("tiff", OIIO::TypeFloat, false));
    EXPECT_TRUE(holds_data_channels("tiff", OIIO::TypeHalf, false));
    EXPECT_FALSE(holds_data_channels("tiff", OIIO::TypeUInt16, false));
    EXPECT_TRUE(holds_data_channels("tiff", OIIO::TypeUInt8, true));
    for (const char* f : {"png", "jpeg", "dpx", "pfm", "hdr", "pnm"})
        EXPECT_FALSE(holds_data_channels(f, OIIO::TypeUInt8, true)) << f;

    OIIO::ImageBuf img = make_image(2, 2, 5, [](int, int, int c) { return float(c); });
    img.specmod().channelnames = {"R", "G", "Z", "B", "A"};
    OIIO::ImageBuf kept;
    std::vector<std::string> dropped;
    ASSERT_TRUE(keep_display_channels(img, kept, "", dropped));
    EXPECT_EQ(dropped, (std::vector<std::string>{"Z"}));
    EXPECT_EQ(names_of(kept), (std::vector<std::string>{"R", "G", "B", "A"}));
    EXPECT_EQ(kept.spec().alpha_channel, 3);
    EXPECT_EQ(px(kept, 1, 1, 2), 3.0f);
    EXPECT_EQ(px(kept, 1, 1, 3), 4.0f);
    OIIO::ImageBuf rgba = make_image(2, 2, 4, [](int, int, int c) { return float(c); });
    EXPECT_FALSE(keep_display_channels(rgba, kept, "", dropped));
    EXPECT_TRUE(dropped.empty());
}
