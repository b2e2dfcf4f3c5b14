// The channel roles of channels.h: colour, alpha and data, found by name.
// OIIO's ImageSpec knows only alpha_channel and z_channel (and treats the
// first three as colour); a render's layers (diffuse.R, ...) and a
// luminance image need the rule below, so it is written here once.
#include "hdrfilm/channels.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>

namespace hdrfilm {

using namespace OIIO;

namespace {

std::string name_of(const ImageSpec& s, int c)
{
    return c < int(s.channelnames.size()) ? s.channelnames[c] : std::string(s.channel_name(c));
}

// "diffuse.R" -> ("diffuse", "R"); "R" -> ("", "R").
std::pair<std::string, std::string> split(const std::string& name)
{
    const size_t dot = name.rfind('.');
    if (dot == std::string::npos)
        return {"", name};
    return {name.substr(0, dot), name.substr(dot + 1)};
}

// The first channel of `layer` whose own name is `suffix` (case-insensitive).
int find(const ImageSpec& s, const std::string& layer, const char* suffix)
{
    for (int c = 0; c < s.nchannels; ++c) {
        auto [pre, own] = split(name_of(s, c));
        if (Strutil::iequals(pre, layer) && Strutil::iequals(own, suffix))
            return c;
    }
    return -1;
}

std::string channel_list(const ImageSpec& s)
{
    std::vector<std::string> names;
    for (int c = 0; c < s.nchannels && c < 12; ++c)
        names.push_back(name_of(s, c));
    std::string out = Strutil::join(names, ", ");
    if (s.nchannels > 12)
        out += Strutil::fmt::format(" and {} more", s.nchannels - 12);
    return out;
}

std::vector<std::string> layers_of(const ImageSpec& s)
{
    std::vector<std::string> out;
    for (int c = 0; c < s.nchannels; ++c) {
        std::string pre = split(name_of(s, c)).first;
        if (!pre.empty() && std::find(out.begin(), out.end(), pre) == out.end())
            out.push_back(pre);
    }
    return out;
}

}  // namespace

std::vector<int> ChannelRoles::working_order() const
{
    std::vector<int> order = colour;
    if (alpha >= 0)
        order.push_back(alpha);
    order.insert(order.end(), data.begin(), data.end());
    return order;
}

bool channel_roles(const ImageSpec& spec, const std::string& layer, ChannelRoles& roles,
                   std::string& err)
{
    roles = ChannelRoles();
    const int r = find(spec, layer, "R"), g = find(spec, layer, "G"), b = find(spec, layer, "B");
    const int x = find(spec, layer, "X"), y = find(spec, layer, "Y"), z = find(spec, layer, "Z");
    if (r >= 0 && g >= 0 && b >= 0) {
        roles.colour = {r, g, b};
    } else if (x >= 0 && y >= 0 && z >= 0) {
        roles.colour = {x, y, z};  // an XYZ image: its colour space says so
    } else if (y >= 0) {
        roles.colour = {y};  // luminance
    } else if (layer.empty() && spec.nchannels == 1) {
        // The only channel of a one-channel image is luminance, unless its
        // name says it is alpha or depth.
        auto [pre, own] = split(name_of(spec, 0));
        if (pre.empty()
            && !(Strutil::iequals(own, "A") || Strutil::iequals(own, "Z")
                 || Strutil::iequals(own, "alpha") || Strutil::iequals(own, "depth")))
            roles.colour = {0};
    }
    if (roles.colour.empty()) {
        if (!layer.empty()) {
            err = Strutil::fmt::format("no layer '{}' with colour channels ({}.R, {}.G, {}.B or "
                                       "{}.Y): it has {}", layer, layer, layer, layer, layer,
                                       channel_list(spec));
        } else {
            err = "no colour channels (R, G, B or Y): it has " + channel_list(spec);
            std::vector<std::string> layers = layers_of(spec);
            if (!layers.empty())
                err += " (--layer NAME picks one of its layers: " + Strutil::join(layers, ", ")
                       + ")";
        }
        return false;
    }
    roles.alpha = find(spec, layer, "A");
    for (int c = 0; c < spec.nchannels; ++c)
        if (c != roles.alpha
            && std::find(roles.colour.begin(), roles.colour.end(), c) == roles.colour.end())
            roles.data.push_back(c);
    return true;
}

int colour_channels(const ImageSpec& spec)
{
    if (spec.nchannels < 3)
        return 1;
    return Strutil::iequals(split(name_of(spec, 0)).second, "Y") ? 1 : 3;
}

int display_channels(const ImageSpec& spec)
{
    const int k = colour_channels(spec);
    return spec.alpha_channel == k && k < spec.nchannels ? k + 1 : k;
}

namespace {

bool identity(const std::vector<int>& order, int n)
{
    if (int(order.size()) != n)
        return false;
    for (int i = 0; i < n; ++i)
        if (order[i] != i)
            return false;
    return true;
}

// `img` with its channels in `order` (names and metadata following them).
void reorder(ImageBuf& img, const std::vector<int>& order)
{
    ImageBuf out;
    ImageBufAlgo::channels(out, img, int(order.size()), order, {}, {}, true);
    img = std::move(out);
}

}  // namespace

bool to_working(ImageBuf& img, const ChannelRoles& roles)
{
    const std::vector<int> order = roles.working_order();
    const bool moved = !identity(order, img.nchannels());
    if (moved)
        reorder(img, order);
    img.specmod().alpha_channel = roles.alpha >= 0 ? int(roles.colour.size()) : -1;
    return moved;
}

void from_working(ImageBuf& img, const ImageSpec& original, const ChannelRoles& roles)
{
    const ImageSpec& s = img.spec();
    const int k = colour_channels(s);
    std::vector<int> order;
    std::vector<bool> used(s.nchannels, false);
    // The colour channels back in their places when the tool kept their
    // number, else together where the first was.
    const bool same = k == int(roles.colour.size());
    bool colour_placed = false;
    for (int c = 0; c < original.nchannels; ++c) {
        auto it = std::find(roles.colour.begin(), roles.colour.end(), c);
        if (it != roles.colour.end()) {
            if (same) {
                const int i = int(it - roles.colour.begin());
                order.push_back(i), used[i] = true;
            } else if (!std::exchange(colour_placed, true)) {
                for (int i = 0; i < k; ++i)
                    order.push_back(i), used[i] = true;
            }
            continue;
        }
        const std::string name = name_of(original, c);
        for (int i = k; i < s.nchannels; ++i)
            if (!used[i] && name_of(s, i) == name) {
                order.push_back(i), used[i] = true;
                break;
            }
    }
    for (int i = 0; i < s.nchannels; ++i)
        if (!used[i])
            order.push_back(i);
    if (!identity(order, s.nchannels))
        reorder(img, order);
    // The input's alpha, where it now is.
    const std::string alpha = original.alpha_channel >= 0 ? name_of(original, original.alpha_channel) : "";
    int a = -1;
    for (int i = 0; i < img.nchannels() && !alpha.empty(); ++i)
        if (name_of(img.spec(), i) == alpha)
            a = i;
    img.specmod().alpha_channel = a;
}

bool holds_data_channels(const std::string& fmt, TypeDesc dtype, bool keep_tiff)
{
    if (fmt == "exr")
        return true;
    if (fmt == "tiff")
        return keep_tiff || dtype == TypeUnknown || dtype.basetype == TypeDesc::FLOAT
               || dtype.basetype == TypeDesc::HALF;
    return false;
}

bool keep_display_channels(const ImageBuf& src, ImageBuf& dst, const std::string& layer,
                           std::vector<std::string>& dropped)
{
    dropped.clear();
    ChannelRoles roles;
    std::string err;
    if (!channel_roles(src.spec(), layer, roles, err))
        return false;
    std::vector<int> keep = roles.colour;
    if (roles.alpha >= 0)
        keep.push_back(roles.alpha);
    if (identity(keep, src.nchannels()))
        return false;
    for (int c : roles.data)
        dropped.push_back(name_of(src.spec(), c));
    ImageBufAlgo::channels(dst, src, int(keep.size()), keep, {}, {}, true);
    dst.specmod().alpha_channel = roles.alpha >= 0 ? int(roles.colour.size()) : -1;
    return true;
}

}  // namespace hdrfilm
