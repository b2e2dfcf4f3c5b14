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
    BloomParams p;
    auto& ap = tool.args();
    ap.separator("hdrbloom options:");
    tool.num_arg("--radius", "R", &p.radius, 0, 100).help("d = R * max(width, height) / 2 (default 0.2, pbrt's)");
    tool.num_arg("--radius-px", "D", &p.radius_px, 0, 1e6).help("d in pixels, instead of --radius");
    tool.num_arg("--weight", "W", &p.weight, 0, 1).help("out = (1 - W) in + W bloom (default 0.2)");
    ap.arg("--include-center", &p.include_center).help("Let each pixel feed its own glow (pbrt leaves it out)");
    tool.num_arg("--threshold", "T", &p.threshold, 0, 1e30)
        .help("Only luminance above T glows, added: out = in + W bloom (default off)");
    tool.choice_arg("--method", "M", &p.method, kBloomMethods)
        .help("direct (the definition), fft (the same by FFT), fast (reduced resolution), "
              "auto (direct if cheap, else fast if its check passes, else fft; the default)");
    tool.num_arg("--tolerance", "E", &p.tolerance, 1e-9, 1)
        .help("per-pixel error allowed, relative to the mean luminance: fast's factor follows it, "
              "auto checks it (default 1e-3)");
    tool.parse(argc, argv);

    tool.run([&](Frame& f) {
        BloomParams fp = p;
        std::string err;
        if (!tool.colors().luminance_weights(tool.input_colorspace(f.image, f.label), fp.luma, err))
            tool.fail(f.label, err);
        BloomReport rep;
        if (!bloom(f.image, f.image, fp, &rep, {}, tool.threads()))
            tool.fail(f.label, f.image.geterror());
        if (tool.verbose()) {
            std::fprintf(stderr, "hdrbloom: d = %.4g px, method %s%s",
                         bloom_radius_px(fp, f.image.spec().width, f.image.spec().height),
                         name_of(kBloomMethods, rep.used),
                         fp.method == BloomMethod::Auto ? " (auto)" : "");
            if (rep.used == BloomMethod::Fast)
                std::fprintf(stderr, ", factor %d, %d bright pixels summed exactly, %d near fields "
                                     "corrected", rep.factor, rep.splatted, rep.near);
            if (fp.method == BloomMethod::Auto && rep.checked_error > 0)
                std::fprintf(stderr, ", fast's checked error %.3g of the mean luminance",
                             rep.checked_error);
            std::fprintf(stderr, "\n");
        }
        tool.mark("bloom");
    });
    return kExitOk;
}
