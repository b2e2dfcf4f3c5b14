// hdrgamma: XYZ / scene-linear RGB -> display RGB, out-of-gamut handling and
// display encoding through OpenColorIO.  The algorithm is lib/display.cpp.
#include "hdrfilm/display.h"
#include "hdrfilm/tool.h"

#include <OpenImageIO/strutil.h>

#include <string_view>
#include <utility>

using namespace hdrfilm;

int main(int argc, const char** argv)
{
    Tool tool("hdrgamma", "display-relative linear RGB to display RGB (gamut, then encoding)",
              "hdrgamma render.exr --display sRGB | hdrdither --bits 8 -o frame.png");
    DisplayParams p;
    std::string gamut;
    auto& ap = tool.args();
    ap.separator("hdrgamma options (1.0 in = display white):");
    ap.arg("--display %s:NAME", &p.display)
        .help("OCIO display (default: the config's, sRGB in hdrfilm's; also Rec.1886, G2.2-Rec.709, "
              "Display-P3, P3-D65, Rec.2100-PQ, Rec.2100-HLG; --colorconfig-info lists a config's)");
    ap.arg("--view %s:NAME", &p.view)
        .help("View of the display (default: the display's, Standard in hdrfilm's config; Raw: no encoding)");
    ap.arg("--to %s:COLORSPACE", &p.to).help("Convert to this colour space instead of a display");
    tool.num_arg("--gamma", "G", &p.gamma, 0.1, 10)
        .help("Plain power law instead: Rec.709 primaries, out = in^(1/G)");
    ap.arg("--gamut %s:MODE", &gamut)
        .help("Out of gamut: scale (pbrt: divide by max(r,g,b) if > 1, then negatives to 0; "
              "the default), clip (each channel to [0,1]), none (default with --to)");
    ap.arg("--display-linear %s:COLORSPACE", &p.display_linear)
        .help("Linear space with the display's primaries, where the gamut rule acts (default: "
              "found from the display's colour space)");
    tool.num_arg("--peak-nits", "N", &p.peak_nits, 1, 10000).help("PQ/HLG displays: nits of 1.0 (default 100)");
    bool exact = false;
    ap.arg("--ocio-exact", &exact)
        .help("Encode with OCIO's processor alone (default: a matrix and curves, as sRGB, Rec.1886 "
              "and PQ encode, as the matrix and a table of OCIO's curve values, within 2e-6 of its "
              "codes and faster; docs/color.md)");
    ap.arg("--grey", &p.grey)
        .help("A luminance image (one Y channel), encoded as grey R = G = B: write one channel, not "
              "three");
    tool.list_values("--gamut", kGamuts);
    tool.parse(argc, argv);
    p.tabulate = !exact;
    tool.set_frame_copies(2);  // the peak measured at 2K and 8K (docs/scale.md)
    if (!p.to.empty() && tool.given("--gamma"))
        tool.usage_error("--to and --gamma are alternatives; give one");
    p.gamut = p.to.empty() ? Gamut::Scale : Gamut::None;
    if (!gamut.empty())
        p.gamut = tool.choice("--gamut", gamut, kGamuts);

    const ColorConfig& cfg = tool.colors();
    // The names of the options in use against the config, before any input
    // is read: one it lacks is a usage error, as an unknown --gamut is.
    if (!p.to.empty()) {
        tool.colorspace_arg("--to", p.to);
    } else if (!tool.given("--gamma")) {
        std::string display, view, err;
        if (!find_display_view(cfg, p, display, view, err))
            tool.usage_error(cfg.path() + ": " + err);
        if (!p.display_linear.empty())
            tool.colorspace_arg("--display-linear", p.display_linear);
    }
    // Then what the config makes of them (a space --gamma needs that it
    // lacks, a view naming no colour space: the config's fault, exit 1),
    // in the pipeline from its scene_linear (each frame's own is built
    // from its colour space).
    if (const std::string lin = cfg.find(kDefaultColorSpace); !lin.empty()) {
        DisplayPipeline probe;
        DisplayParams checked = p;
        checked.tabulate = false;  // only its errors are wanted here
        std::string err;
        if (!probe.build(cfg, lin, checked, err))
            tool.fail(cfg.path(), err);
    }
    bool warned = false;
    // The pipeline kept from frame to frame: built again only when a
    // frame's colour space differs from the one before.
    DisplayPipeline pipe;
    tool.run([&](Frame& f) {
        const std::string cs = tool.input_colorspace(f.image, f.label);
        std::string warning;
        if (!display_encode(f.image, f.image, cfg, cs, p, {}, tool.threads(), &warning, &pipe)) {
            // The library's message names its function (ImageBufAlgo's way).
            constexpr std::string_view kPrefix = "display_encode: ";
            std::string err = f.image.geterror();
            if (OIIO::Strutil::starts_with(err, kPrefix))
                err.erase(0, kPrefix.size());
            tool.fail(f.label, err);
        }
        if (!warning.empty() && !std::exchange(warned, true))
            tool.warn(warning);
        tool.mark("display transform");
    });
    return kExitOk;
}
