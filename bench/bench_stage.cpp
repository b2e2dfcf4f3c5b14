// The tools' own stages as a kernel benchmark: each stage's library call,
// made exactly as the tool makes it (the same function, parameters and
// threads, in place on a frame read as the tool reads it), timed on its
// first call (cold, as `tool -v` times it) and as the best of three more
// (warm).  bench/run prints these beside the tools' `-v` stage times on the
// same image, so that the kernel figures and the user's agree or say why.
//   bench_stage CONFIG IMAGE [THREADS [STAGE]]
// With STAGE ("statistics", "operator reinhard02", "display transform",
// ...) that stage alone: its cold call is then the process's first, as the
// tool's is (after the other stages, a stage's buffers came from memory
// they had freed, without the page faults a tool's only frame pays).
// Stages: hdrtonemap statistics and operator (reinhard02, durand02,
// reinhard02-local), hdrgamma's display transform (sRGB), hdrdither's
// dither (blue noise, 8 bits).
#include "hdrfilm/display.h"
#include "hdrfilm/dither.h"
#include "hdrfilm/imageio.h"
#include "hdrfilm/tonemap.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/timer.h>

#include <algorithm>
#include <cstdio>
#include <functional>

using namespace hdrfilm;

namespace {

struct Times {
    double cold, warm;
};

// `setup` (untimed) then `stage` (timed): once cold, then the best of 3.
Times time_stage(const std::function<void()>& setup, const std::function<void()>& stage)
{
    Times t{0, 1e30};
    for (int run = 0; run < 4; ++run) {
        setup();
        OIIO::Timer timer;
        stage();
        const double s = timer();
        if (run == 0)
            t.cold = s;
        else
            t.warm = std::min(t.warm, s);
    }
    return t;
}

void print(const char* tool, const std::string& stage, Times t)
{
    std::printf("%-11s %-28s %10.1f %10.1f\n", tool, stage.c_str(), 1000 * t.cold, 1000 * t.warm);
}

}  // namespace

int main(int argc, char** argv)
{
    if (argc < 3) {
        std::fprintf(stderr, "usage: bench_stage CONFIG IMAGE [THREADS [STAGE]]\n");
        return 2;
    }
    const int nthreads = argc > 3 ? std::atoi(argv[3]) : 0;
    const std::string only = argc > 4 ? argv[4] : "";
    auto want = [&](const std::string& stage) { return only.empty() || only == stage; };
    ColorConfig cfg;
    std::string err, bad;
    if (!cfg.load(argv[1], err)) {
        std::fprintf(stderr, "bench_stage: %s: %s\n", argv[1], err.c_str());
        return 1;
    }
    OIIO::ImageBuf input;
    if (!read_image(argv[2], input, err)) {
        std::fprintf(stderr, "bench_stage: %s: %s\n", argv[2], err.c_str());
        return 1;
    }
    const std::string cs = input.spec().get_string_attribute("oiio:ColorSpace");
    float w[3];
    if (!cfg.luminance_weights(cs, w, err)) {
        std::fprintf(stderr, "bench_stage: %s: %s\n", argv[2], err.c_str());
        return 1;
    }
    std::printf("stages on %s (%dx%d), threads %d: ms, first call (cold) and best of 3 (warm)\n",
                argv[2], input.spec().width, input.spec().height, nthreads);
    std::printf("%-11s %-28s %10s %10s\n", "tool", "stage", "cold", "warm");
    OIIO::ImageBuf img;
    auto fresh = [&] { img = input.copy(OIIO::TypeFloat); };

    // hdrtonemap: ShotStats::frame is its "statistics" stage, tonemap() in
    // place with those statistics and luminance its "operator" stage.
    for (ToneOp op : {ToneOp::Reinhard02, ToneOp::Durand02, ToneOp::Reinhard02Local}) {
        ToneParams p;
        p.op = op;
        ToneStats stats;
        Luminance L;
        ShotStats shot;
        if (!shot.open(p, {}, {}, 0, "", bad, err)) {
            std::fprintf(stderr, "bench_stage: %s\n", err.c_str());
            return 1;
        }
        auto statistics = [&] {
            if (!shot.frame(img, w, 1, false, stats, L, bad, err, nthreads))
                std::fprintf(stderr, "bench_stage: %s\n", err.c_str());
        };
        if (op == ToneOp::Reinhard02 && want("statistics"))
            print("hdrtonemap", "statistics", time_stage(fresh, statistics));
        const std::string stage = std::string("operator ") + tone_op_name(op);
        if (!want(stage))
            continue;
        Times t = time_stage([&] { fresh(), statistics(); }, [&] {
            if (!tonemap(img, img, p, w, &stats, {}, nthreads, L.Yr.empty() ? nullptr : &L))
                std::fprintf(stderr, "bench_stage: %s\n", img.geterror().c_str());
        });
        print("hdrtonemap", stage, t);
    }

    // hdrgamma's "display transform": display_encode in place, sRGB.
    DisplayParams dp;
    dp.gamut = Gamut::Scale;
    if (want("display transform"))
        print("hdrgamma", "display transform", time_stage(fresh, [&] {
            if (!display_encode(img, img, cfg, cs, dp, {}, nthreads))
                std::fprintf(stderr, "bench_stage: %s\n", img.geterror().c_str());
        }));

    // hdrdither's "dither": blue noise, 8 bits, in place.
    DitherParams q;
    q.max_value = 255;
    q.seed = 1;
    if (want("dither"))
        print("hdrdither", "dither", time_stage(fresh, [&] { dither(img, img, q, {}, nthreads); }));
    return 0;
}
