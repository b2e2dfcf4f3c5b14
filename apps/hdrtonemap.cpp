// hdrtonemap: tone reproduction, pbrt's four operators and their peers.
// The algorithms are lib/tonemap/*.cpp; the common model is docs/tonemap.md.
#include "hdrfilm/tonemap.h"
#include "hdrfilm/tool.h"

#include <cstdio>

using namespace hdrfilm;

int main(int argc, const char** argv)
{
    Tool tool("hdrtonemap", "tone reproduction: scene luminance to display-relative values",
              "hdrtonemap --op reinhard02 render.exr | hdrgamma | hdrdither -o frame.png");
    ToneParams p;
    std::string stats_out;
    std::vector<std::string> stats_in;
    auto& ap = tool.args();
    ap.separator("hdrtonemap options (output: 1.0 = display white):");
    tool.choice_arg("--op", "NAME", &p.op, kToneOps)
        .help("linear, maxwhite, contrast, highcontrast, nonlinear, reinhard02 (default), "
              "reinhard02-local, drago03, durand02, ward97");
    tool.num_arg("--scene-nits", "K", &p.common.scene_nits, 1e-6, 1e12)
        .help("cd/m^2 of relative luminance 1.0 (default 683, pbrt's)");
    tool.num_arg("--display-nits", "L", &p.common.display_nits, 1e-3, 1e6)
        .help("Display maximum, cd/m^2 (default 100)");
    tool.num_arg("--saturation", "S", &p.common.saturation, 0, 4)
        .help("Colour: C_out = (C_in/Y_in)^S Y_out (default 1)");
    tool.choice_arg("--accuracy", "A", &p.common.accuracy, kAccuracies)
        .help("Filters of highcontrast, reinhard02-local, durand02: exact, fast (default), draft");
    tool.num_arg("--exposure", "STOPS", &p.linear.exposure, -100, 100)
        .help("linear: out = rgb 2^STOPS (default 0)");
    tool.num_arg("--percentile", "P", &p.maxwhite.percentile, 0, 100)
        .help("maxwhite: map the P-th percentile to white (default 100, the maximum)");
    tool.num_arg("--display-adaptation", "YDA", &p.contrast.display_adaptation, 0, 1e6)
        .help("contrast: display adaptation, cd/m^2 (default display-nits / 2)");
    tool.num_arg("--white", "W", &p.reinhard02.white, 1e-12, 1e30)
        .help("nonlinear: Yw (default log-average); reinhard02: Lwhite (default the maximum)");
    tool.num_arg("--key", "A", &p.reinhard02.key, 1e-4, 100)
        .help("reinhard02, reinhard02-local: key a (default 0.18)");
    tool.num_arg("--bias", "B", &p.drago03.bias, 0.01, 0.99).help("drago03: bias (default 0.85)");
    tool.num_arg("--base-contrast", "C", &p.durand02.base_contrast, 1.0001, 1e6)
        .help("durand02: contrast of the base layer (default 5)");
    tool.num_arg("--fov", "DEG", &p.ward97.fov, 1, 360)
        .help("ward97: field of view across the width, degrees (default 40)");
    ap.arg("--human", &p.ward97.human).help("ward97: the human contrast-sensitivity ceiling");
    tool.file_arg("--stats-out", "FILE", &stats_out)
        .help("Write the statistics (JSON): a frame's, the run's merged, or one file per frame "
              "with a pattern (st.#.json); without -o, only that; with --stats-in and no "
              "INPUT, the files merged");
    double adapt = 0;
    tool.num_arg("--adapt-frames", "N", &adapt, 1, 1e6)
        .help("Stream: each frame's statistics a moving average of the frames' up to it, time "
              "constant N frames (temporal adaptation in one pass)");
    tool.list_option("--stats-in", "Tone map with these frames' merged statistics (a shot; "
                     "FILE may be a pattern, st.#.json, whose files --frames picks)", &stats_in);
    tool.parse(argc, argv);
    tool.set_frame_copies(tone_frame_copies(p.op));
    p.nonlinear.white = p.reinhard02.white;  // one option, two operators' parameters
    p.reinhard02_local.key = p.reinhard02.key;

    ShotStats shot;
    std::string bad, err;
    if (!shot.open(p, stats_in, tool.frames(), adapt, stats_out, bad, err))
        bad.empty() ? tool.usage_error(err) : tool.fail(bad, err);
    // Statistics files merged into one, without an image (a shot's merge step).
    if (!stats_in.empty() && !stats_out.empty() && !tool.input_given() && !tool.given("-o")) {
        if (!write_stats(stats_out, shot.shot(), err))
            tool.fail(stats_out, err);
        return kExitOk;
    }
    const bool map = stats_out.empty() || tool.given("-o");
    tool.run([&](Frame& f) {
        float w[3];
        ToneStats stats;
        Luminance L;
        if (!tool.colors().luminance_weights(tool.input_colorspace(f.image, f.label), w, err))
            tool.fail(f.label, err);
        if (!shot.frame(f.image, w, f.number, tool.verbose(), stats, L, bad, err, tool.threads()))
            tool.fail(bad, err);
        tool.mark("statistics");
        if (!(f.write = map))
            return;
        if (tool.verbose())
            std::fprintf(stderr, "hdrtonemap: %s\n", describe_stats(p, stats, w).c_str());
        if (!tonemap(f.image, f.image, p, w, &stats, {}, tool.threads(), L.Yr.empty() ? nullptr : &L))
            tool.fail(f.label, f.image.geterror());
        tool.mark(std::string("operator ") + tone_op_name(p.op));
    });
    if (!shot.finish(bad, err))
        tool.fail(bad, err);
    return kExitOk;
}
