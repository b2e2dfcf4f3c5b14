// Speed against error of hdrgamma's display step: the OCIO path (at each
// optimisation level) against the exact IEC 61966-2-1 sRGB formula, and the
// dither methods' speed.  Prints one table row per setting.
//   bench_display CONFIG
#include "hdrfilm/display.h"
#include "hdrfilm/dither.h"

#include <OpenImageIO/benchmark.h>
#include <OpenImageIO/imagebuf.h>

#include <cmath>
#include <cstdio>

using namespace hdrfilm;

static double srgb_encode(double v)
{
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
}

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_display CONFIG\n");
        return 2;
    }
    ColorConfig cfg;
    std::string err;
    if (!cfg.load(argv[1], err)) {
        std::fprintf(stderr, "bench_display: %s: %s\n", argv[1], err.c_str());
        return 1;
    }
    // A 0..1 ramp of 2^20 values as a 1024x1024 RGB image.
    const int w = 1024, h = 1024;
    OIIO::ImageBuf ramp(OIIO::ImageSpec(w, h, 3, OIIO::TypeFloat));
    float* p0 = static_cast<float*>(ramp.localpixels());
    for (int i = 0; i < w * h; ++i)
        for (int c = 0; c < 3; ++c)
            p0[3 * i + c] = float(i) / (w * h - 1);

    struct Level { const char* name; OCIO::OptimizationFlags flags; };
    const Level levels[] = {
        {"lossless", OCIO::OPTIMIZATION_LOSSLESS}, {"very-good", OCIO::OPTIMIZATION_VERY_GOOD},
        {"good", OCIO::OPTIMIZATION_GOOD},         {"draft", OCIO::OPTIMIZATION_DRAFT},
        {"default", OCIO::OPTIMIZATION_DEFAULT},
    };
    std::printf("hdrgamma sRGB display step, lin_rec709 ramp 0..1, %dx%d px, 1 thread\n", w, h);
    std::printf("%-12s %12s %14s %14s\n", "ocio level", "ms/Mpx", "max |err|", "max err (8-bit codes)");
    for (const Level& L : levels) {
        DisplayParams p;
        p.optimization = L.flags;
        OIIO::ImageBuf out;
        OIIO::Benchmarker bench;
        bench.iterations(1).trials(5).indent(0).units(OIIO::Benchmarker::Unit::ms);
        bench.verbose(false);
        bench(L.name, [&] {
            out = ramp.copy(OIIO::TypeFloat);
            display_encode(out, out, cfg, "lin_rec709", p, {}, 1);
        });
        double worst = 0;
        const float* q = static_cast<const float*>(out.localpixels());
        for (int i = 0; i < w * h; ++i)
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, std::abs(q[3 * i + c] - srgb_encode(p0[3 * i + c])));
        double ms = bench.median() * 1000.0 / (w * h / 1e6);
        std::printf("%-12s %12.2f %14.3g %14.3g\n", L.name, ms, worst, worst * 255);
    }

    // The curve alone, to separate its error from the matrices': pbrt's
    // Rec.709 -> XYZ matrix (lin_rec709) against the builtin display's own.
    {
        auto t = OCIO::ExponentWithLinearTransform::Create();
        t->setGamma({2.4, 2.4, 2.4, 1});
        t->setOffset({0.055, 0.055, 0.055, 0});
        t->setDirection(OCIO::TRANSFORM_DIR_INVERSE);
        auto proc = cfg.config()->getProcessor(t)->getDefaultCPUProcessor();
        OIIO::ImageBuf out = ramp.copy(OIIO::TypeFloat);
        apply_processor(out, proc, 1);
        double worst = 0;
        const float* q = static_cast<const float*>(out.localpixels());
        for (int i = 0; i < w * h; ++i)
            worst = std::max(worst, std::abs(q[3 * i] - srgb_encode(p0[3 * i])));
        std::printf("%-12s %12s %14.3g %14.3g   (sRGB curve alone, no matrices)\n", "curve", "",
                    worst, worst * 255);
    }

    std::printf("\nhdrdither on the encoded ramp, %dx%d px, 1 thread\n", w, h);
    std::printf("%-16s %12s\n", "method", "ms/Mpx");
    OIIO::ImageBuf enc = ramp.copy(OIIO::TypeFloat);
    display_encode(enc, enc, cfg, "lin_rec709", {}, {}, 1);
    blue_noise_mask();  // made once per process; not part of the per-image cost
    for (DitherMethod m : {DitherMethod::None, DitherMethod::Uniform, DitherMethod::TPDF,
                           DitherMethod::Ordered, DitherMethod::BlueNoise,
                           DitherMethod::FloydSteinberg}) {
        DitherParams dp;
        dp.method = m;
        OIIO::ImageBuf out;
        OIIO::Benchmarker bench;
        bench.iterations(1).trials(5).verbose(false);
        bench(dither_method_name(m), [&] { dither(out, enc, dp, {}, 1); });
        std::printf("%-16s %12.2f\n", dither_method_name(m), bench.median() * 1000.0 / (w * h / 1e6));
    }
    return 0;
}
