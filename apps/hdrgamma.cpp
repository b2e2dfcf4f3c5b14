// hdrgamma: XYZ / scene-linear RGB -> display RGB, out-of-gamut handling and
// display encoding through OpenColorIO.  The algorithm is lib/display.cpp.
#include "hdrfilm/display.h"
#include "hdrfilm/tool.h"

using namespace hdrfilm;

int main(int argc, const char** argv)
{
    Tool tool("hdrgamma", "display-relative linear RGB to display RGB (gamut, then encoding)",
              "hdrgamma render.exr --display sRGB | hdrdither --bits 8 -o frame.png");
    std::string display = "sRGB", view = "Standard", to, gamma, gamut, linear, peak = "100";
    auto& ap = tool.args();
    ap.separator("hdrgamma options (1.0 in = display white):");
    ap.arg("--display %s:NAME", &display)
        .help("OCIO display (default sRGB; also Rec.1886, G2.2-Rec.709, Display-P3, P3-D65, "
              "Rec.2100-PQ, Rec.2100-HLG)");
    ap.arg("--view %s:NAME", &view).help("View of the display (default Standard; Raw: no encoding)");
    ap.arg("--to %s:COLORSPACE", &to).help("Convert to this colour space instead of a display");
    ap.arg("--gamma %s:G", &gamma).help("Plain power law instead: Rec.709 primaries, out = in^(1/G)");
    ap.arg("--gamut %s:MODE", &gamut)
        .help("Out of gamut: scale (pbrt: divide by max(r,g,b) if > 1, then negatives to 0; "
              "the default), clip (each channel to [0,1]), none (default with --to)");
    ap.arg("--display-linear %s:COLORSPACE", &linear)
        .help("Linear space with the display's primaries (for displays of other configs)");
    ap.arg("--peak-nits %s:N", &peak).help("PQ/HLG displays: nits of 1.0 (default 100)");
    tool.parse(argc, argv);

    DisplayParams p;
    p.display = display;
    p.view = view;
    p.to = to;
    p.display_linear = linear;
    int modes = int(!to.empty()) + int(!gamma.empty());
    if (modes > 1)
        tool.usage_error("--to and --gamma are alternatives; give one");
    if (!gamma.empty())
        p.gamma = float(tool.number("--gamma", gamma, 0.1, 10));
    p.peak_nits = float(tool.number("--peak-nits", peak, 1, 10000));
    p.gamut = to.empty() ? Gamut::Scale : Gamut::None;
    if (!gamut.empty() && !parse_gamut(gamut, p.gamut))
        tool.usage_error("--gamut: '" + gamut + "' is not scale, clip or none");

    OIIO::ImageBuf img = tool.read_input();
    const ColorConfig& cfg = tool.colors();
    if (!to.empty() && cfg.find(to).empty())
        tool.fail(cfg.path(), "unknown colour space '" + to + "'");
    std::string src = tool.input_colorspace(img);
    std::string err;
    if (!display_encode(img, cfg, src, p, err, tool.threads()))
        tool.fail(tool.input(), err);
    tool.mark("display transform");
    tool.write_output(img);
    return kExitOk;
}
