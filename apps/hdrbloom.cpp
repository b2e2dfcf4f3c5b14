// hdrbloom: the glow of pbrt's imaging pipeline, (1 - r/d)^4 blended by a
// weight.  The algorithm is lib/bloom/.
#include "hdrfilm/bloom.h"
#include "hdrfilm/tool.h"

#include <cstdio>

using namespace hdrfilm;

int main(int argc, const char** argv)
{
    Tool tool("hdrbloom", "make bright areas glow: pbrt's (1 - r/d)^4 filter, blended",
              "hdrbloom --radius 0.2 --weight 0.1 render.exr | hdrtonemap | hdrgamma | hdrdither -o frame.png");
    std::string radius = "0.2", radius_px, weight = "0.2", threshold, method = "auto",
                tolerance = "1e-3";
    bool include_center = false;
    auto& ap = tool.args();
    ap.separator("hdrbloom options:");
    ap.arg("--radius %s:R", &radius).help("d = R * max(width, height) / 2 (default 0.2, pbrt's)");
    ap.arg("--radius-px %s:D", &radius_px).help("d in pixels, instead of --radius");
    ap.arg("--weight %s:W", &weight).help("out = (1 - W) in + W bloom (default 0.2)");
    ap.arg("--include-center", &include_center).help("Let each pixel feed its own glow (pbrt leaves it out)");
    ap.arg("--threshold %s:T", &threshold)
        .help("Only luminance above T glows, added: out = in + W bloom (default off)");
    ap.arg("--method %s:M", &method)
        .help("direct (the definition), fft (the same by FFT), fast (reduced resolution), "
              "auto (direct if cheap, else fast if its check passes, else fft; the default)");
    ap.arg("--tolerance %s:E", &tolerance)
        .help("auto: per-pixel error allowed, relative to the mean luminance (default 1e-3)");
    tool.parse(argc, argv);

    BloomParams p;
    p.radius = tool.number("--radius", radius, 0, 100);
    if (!radius_px.empty())
        p.radius_px = tool.number("--radius-px", radius_px, 0, 1e6);
    p.weight = tool.number("--weight", weight, 0, 1);
    p.include_center = include_center;
    if (!threshold.empty())
        p.threshold = tool.number("--threshold", threshold, 0, 1e30);
    p.method = tool.choice("--method", method, kBloomMethods);
    p.tolerance = tool.number("--tolerance", tolerance, 1e-9, 1);

    OIIO::ImageBuf img = tool.read_input();
    std::string err;
    if (!tool.colors().luminance_weights(tool.input_colorspace(img), p.luma, err))
        tool.fail(tool.input(), err);
    BloomReport rep;
    if (!bloom(img, img, p, &rep, {}, tool.threads()))
        tool.fail(tool.input(), img.geterror());
    if (tool.verbose()) {
        std::fprintf(stderr, "hdrbloom: d = %.4g px, method %s%s",
                     bloom_radius_px(p, img.spec().width, img.spec().height),
                     name_of(kBloomMethods, rep.used),
                     p.method == BloomMethod::Auto ? " (auto)" : "");
        if (rep.used == BloomMethod::Fast)
            std::fprintf(stderr, ", factor %d, %d bright pixels summed exactly, %d near fields "
                                 "corrected", rep.factor, rep.splatted, rep.near);
        if (p.method == BloomMethod::Auto && rep.checked_error > 0)
            std::fprintf(stderr, ", fast's checked error %.3g of the mean luminance",
                         rep.checked_error);
        std::fprintf(stderr, "\n");
    }
    tool.mark("bloom");
    tool.write_output(img);
    return kExitOk;
}
