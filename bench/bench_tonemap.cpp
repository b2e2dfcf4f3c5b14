// Speed against error of hdrtonemap's local operators: each accuracy setting
// against the exact reference (the same operator with exact filters), and
// the time of every operator on a full frame.
//   bench_tonemap IMAGE.exr
#include "hdrfilm/imageio.h"
#include "hdrfilm/tonemap.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/timer.h>

#include <cstdio>

using namespace hdrfilm;

static const float kW[3] = {0.212671f, 0.715160f, 0.072169f};

static double seconds(const std::function<void()>& f)
{
    OIIO::Timer t;
    f();
    return t();
}

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_tonemap IMAGE\n");
        return 2;
    }
    OIIO::ImageBuf full;
    std::string err;
    if (!read_image(argv[1], full, err)) {
        std::fprintf(stderr, "bench_tonemap: %s: %s\n", argv[1], err.c_str());
        return 1;
    }
    Luminance Lf = luminance(full, kW);
    ToneStats sf = compute_stats(Lf, 683);
    std::printf("every operator, scale computation on %dx%d, 2 threads (fast filters)\n",
                Lf.width, Lf.height);
    std::printf("%-18s %10s\n", "operator", "ms");
    for (ToneOp op : {ToneOp::Linear, ToneOp::MaxWhite, ToneOp::Contrast, ToneOp::HighContrast,
                      ToneOp::Nonlinear, ToneOp::Reinhard02, ToneOp::Reinhard02Local,
                      ToneOp::Drago03, ToneOp::Durand02, ToneOp::Ward97}) {
        ToneParams p;
        p.op = op;
        double t = seconds([&] { tone_scale(Lf, sf, p); });
        std::printf("%-18s %10.1f\n", tone_op_name(op), 1000 * t);
    }

    std::printf("\nlocal operators: accuracy settings against the exact filters\n");
    std::printf("%-18s %-9s %10s %10s %12s %12s\n", "operator", "accuracy", "size", "ms",
                "mean rel err", "max rel err");
    for (ToneOp op : {ToneOp::HighContrast, ToneOp::Reinhard02Local, ToneOp::Durand02}) {
        // The exact references are slow (direct sums): a reduced frame.
        const int w = op == ToneOp::Durand02 ? 256 : 512, h = w / 2;
        OIIO::ImageBuf small = OIIO::ImageBufAlgo::resize(full, "", 0, OIIO::ROI(0, w, 0, h, 0, 1, 0, 3));
        Luminance L = luminance(small, kW);
        ToneStats s = compute_stats(L, 683);
        ToneParams p;
        p.op = op;
        p.common.accuracy = Accuracy::Exact;
        std::vector<float> exact;
        double te = seconds([&] { exact = tone_scale(L, s, p); });
        std::printf("%-18s %-9s %5dx%-4d %10.1f %12s %12s\n", tone_op_name(op), "exact", w, h,
                    1000 * te, "0", "0");
        for (Accuracy a : {Accuracy::Fast, Accuracy::Draft}) {
            p.common.accuracy = a;
            std::vector<float> got;
            double t = seconds([&] { got = tone_scale(L, s, p); });
            double sum = 0, worst = 0;
            for (size_t i = 0; i < got.size(); ++i) {
                double e = exact[i] > 0 ? std::abs(got[i] - exact[i]) / exact[i] : 0;
                sum += e, worst = std::max(worst, e);
            }
            std::printf("%-18s %-9s %5dx%-4d %10.1f %12.3g %12.3g\n", tone_op_name(op),
                        a == Accuracy::Fast ? "fast" : "draft", w, h, 1000 * t,
                        sum / got.size(), worst);
        }
    }
    return 0;
}
