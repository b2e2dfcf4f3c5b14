// Which channels of an image are colour, which alpha and which data: the
// one rule every tool follows (README, "channels"), as renders have them.
//
//   colour  R, G, B by name (case-insensitive), or X, Y, Z together (an
//           XYZ image), or a luminance channel Y alone (or the only channel
//           of a one-channel image): unprefixed, or those of the layer
//           asked for (--layer diffuse: diffuse.R, diffuse.G, diffuse.B)
//   alpha   A (or the layer's A)
//   data    everything else (Z, other layers' channels, ...): tone
//           mapping, bloom, gamma and dither never change it, and only
//           formats that can hold it (EXR, float TIFF, TIFF with
//           --keep-channels) get it
//
// The algorithms (algo.h) see an image in *working order*: its colour
// channels first (three, or one for luminance), then alpha if it has one,
// then the data channels.  Tool's frame loop puts each frame in that order
// before the tool works on it and back in the input's order after
// (to_working(), from_working()); an ordinary RGB or RGBA image is in
// working order already and is not copied.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <string>
#include <vector>

namespace hdrfilm {

/// The roles of an image's channels, as indices into its channel list.
struct ChannelRoles {
    std::vector<int> colour;  ///< R, G, B (or X, Y, Z), or Y alone: 3 or 1
    int alpha = -1;           ///< A (the layer's), or -1
    std::vector<int> data;    ///< every other channel, in the image's order
    bool luminance() const { return colour.size() == 1; }
    /// The channels in working order: colour, alpha, data.
    std::vector<int> working_order() const;
};

/// The roles of `spec`'s channels; `layer` "" takes the unprefixed channels,
/// else LAYER.R, LAYER.G, ... (LAYER.Y, LAYER.A).  False, with a one-line
/// `err` naming the channels (or layers) the image has, when it has no
/// colour channels.
bool channel_roles(const OIIO::ImageSpec& spec, const std::string& layer, ChannelRoles& roles,
                   std::string& err);

/// For an image in working order: its colour channels, 1 when it is a
/// luminance image (its first channel is Y, or it has one channel), else 3.
int colour_channels(const OIIO::ImageSpec& spec);
/// For an image in working order: colour_channels() plus one if alpha
/// follows them -- the channels a display format keeps.
int display_channels(const OIIO::ImageSpec& spec);

/// Puts `img` in working order (roles from channel_roles() of its spec);
/// does nothing when it is already.  Sets the spec's alpha_channel.
/// Returns whether it reordered.
bool to_working(OIIO::ImageBuf& img, const ChannelRoles& roles);
/// Back to the order of `original` (the spec before to_working(), whose
/// roles are `roles`), by
/// name: the colour channels where they were, or if the tool changed their
/// number (hdrgamma makes a luminance image R, G, B) together where the
/// first was; the others where they were; the input's alpha_channel.  Channels the
/// tool added or renamed go last.
void from_working(OIIO::ImageBuf& img, const OIIO::ImageSpec& original,
                  const ChannelRoles& roles);

/// Whether format `fmt` (WriteOptions' names) written as `dtype` holds
/// data channels: EXR, TIFF in half or float, and any TIFF when
/// `keep_tiff` (--keep-channels).  The others keep colour and alpha only.
bool holds_data_channels(const std::string& fmt, OIIO::TypeDesc dtype, bool keep_tiff);

/// `src`'s colour channels and alpha only (colour first, then alpha) into
/// `dst`, `dropped` receiving the names of the others; true if so.  False
/// (`dst` untouched, `dropped` empty) when `src` has nothing else, or no
/// colour channels to keep.
bool keep_display_channels(const OIIO::ImageBuf& src, OIIO::ImageBuf& dst,
                           const std::string& layer, std::vector<std::string>& dropped);

}  // namespace hdrfilm
