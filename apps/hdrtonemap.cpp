// hdrtonemap: tone reproduction, pbrt's four operators and their peers.
// The algorithms are lib/tonemap/*.cpp; the common model is docs/tonemap.md.
#include "hdrfilm/tonemap.h"
#include "hdrfilm/tool.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

using namespace hdrfilm;

int main(int argc, const char** argv)
{
    // --stats-in takes one or more files: gather them before the parser.
    std::vector<std::string> stats_in;
    std::vector<const char*> args;
    bool output_given = false;
    for (int i = 0; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--stats-in")) {
            while (i + 1 < argc && argv[i + 1][0] != '-')
                stats_in.emplace_back(argv[++i]);
            if (stats_in.empty()) {
                std::fprintf(stderr, "hdrtonemap: --stats-in needs at least one FILE.json "
                                     "(try 'hdrtonemap --help')\n");
                return kExitUsage;
            }
            continue;
        }
        output_given |= !std::strcmp(argv[i], "-o");
        args.push_back(argv[i]);
    }

    Tool tool("hdrtonemap", "tone reproduction: scene luminance to display-relative values",
              "hdrtonemap --op reinhard02 render.exr | hdrgamma | hdrdither -o frame.png");
    std::string op = "reinhard02", K = "683", Ldmax = "100", sat = "1", acc = "fast";
    std::string exposure = "0", percentile = "100", yda, white, key = "0.18", bias = "0.85";
    std::string contrast = "5", fov = "40", stats_out;
    bool human = false;
    auto& ap = tool.args();
    ap.separator("hdrtonemap options (output: 1.0 = display white):");
    ap.arg("--op %s:NAME", &op)
        .help("linear, maxwhite, contrast, highcontrast, nonlinear, reinhard02 (default), "
              "reinhard02-local, drago03, durand02, ward97");
    ap.arg("--scene-nits %s:K", &K).help("cd/m^2 of relative luminance 1.0 (default 683, pbrt's)");
    ap.arg("--display-nits %s:L", &Ldmax).help("Display maximum, cd/m^2 (default 100)");
    ap.arg("--saturation %s:S", &sat).help("Colour: C_out = (C_in/Y_in)^S Y_out (default 1)");
    ap.arg("--accuracy %s:A", &acc)
        .help("Filters of highcontrast, reinhard02-local, durand02: exact, fast (default), draft");
    ap.arg("--exposure %s:STOPS", &exposure).help("linear: out = rgb 2^STOPS (default 0)");
    ap.arg("--percentile %s:P", &percentile).help("maxwhite: map the P-th percentile to white (default 100, the maximum)");
    ap.arg("--display-adaptation %s:YDA", &yda).help("contrast: display adaptation, cd/m^2 (default display-nits / 2)");
    ap.arg("--white %s:W", &white).help("nonlinear: Yw (default log-average); reinhard02: Lwhite (default the maximum)");
    ap.arg("--key %s:A", &key).help("reinhard02, reinhard02-local: key a (default 0.18)");
    ap.arg("--bias %s:B", &bias).help("drago03: bias (default 0.85)");
    ap.arg("--base-contrast %s:C", &contrast).help("durand02: contrast of the base layer (default 5)");
    ap.arg("--fov %s:DEG", &fov).help("ward97: field of view across the width, degrees (default 40)");
    ap.arg("--human", &human).help("ward97: the human contrast-sensitivity ceiling");
    ap.arg("--stats-out %s:FILE", &stats_out)
        .help("Write the frame's statistics (JSON); without -o, only that");
    ap.arg("--stats-in FILE...").help("Tone map with these frames' merged statistics (a shot)");
    tool.parse(int(args.size()), args.data());

    ToneParams p;
    if (!parse_tone_op(op, p.op))
        tool.usage_error("--op: '" + op + "' is not an operator (see --help)");
    if (acc == "exact")
        p.common.accuracy = Accuracy::Exact;
    else if (acc == "draft")
        p.common.accuracy = Accuracy::Draft;
    else if (acc != "fast")
        tool.usage_error("--accuracy: '" + acc + "' is not exact, fast or draft");
    p.common.scene_nits = tool.number("--scene-nits", K, 1e-6, 1e12);
    p.common.display_nits = tool.number("--display-nits", Ldmax, 1e-3, 1e6);
    p.common.saturation = tool.number("--saturation", sat, 0, 4);
    p.linear.exposure = tool.number("--exposure", exposure, -100, 100);
    p.maxwhite.percentile = tool.number("--percentile", percentile, 0, 100);
    if (!yda.empty())
        p.contrast.display_adaptation = tool.number("--display-adaptation", yda, 0, 1e6);
    if (!white.empty())
        p.nonlinear.white = p.reinhard02.white = tool.number("--white", white, 1e-12, 1e30);
    p.reinhard02.key = p.reinhard02_local.key = tool.number("--key", key, 1e-4, 100);
    p.drago03.bias = tool.number("--bias", bias, 0.01, 0.99);
    p.durand02.base_contrast = tool.number("--base-contrast", contrast, 1.0001, 1e6);
    p.ward97.fov = tool.number("--fov", fov, 1, 360);
    p.ward97.human = human;

    OIIO::ImageBuf img = tool.read_input();
    if (img.nchannels() < 3)
        tool.fail(tool.input(), OIIO::Strutil::fmt::format("needs 3 colour channels, has {}", img.nchannels()));
    const std::string cs = tool.input_colorspace(img);
    float w[3];
    std::string err;
    if (!tool.colors().luminance_weights(cs, w, err))
        tool.fail(tool.input(), err);

    Luminance L = luminance(img, w, tool.threads());
    // The frame's own statistics: for --stats-out, or for the operator when
    // no shot statistics replace them (linear and durand02 use none).
    const bool uses_stats = !(p.op == ToneOp::Linear || p.op == ToneOp::Durand02);
    const bool own = !stats_out.empty() || (stats_in.empty() && (uses_stats || tool.verbose()));
    ToneStats stats;
    if (own) {
        stats = compute_stats(L, p.common.scene_nits, tool.threads());
        if (!stats_out.empty() || tone_needs_fovea(p.op))
            add_fovea_stats(stats, L, p.common.scene_nits, p.ward97.fov);
    }
    tool.mark("statistics");
    if (!stats_out.empty()) {
        std::string tmp = stats_out + ".tmp";
        {
            std::ofstream f(tmp);
            f << stats.to_json();
            if (!f)
                tool.fail(stats_out, "cannot write the statistics");
        }
        if (std::rename(tmp.c_str(), stats_out.c_str()) != 0)
            tool.fail(stats_out, "cannot write the statistics");
        if (!output_given)
            return kExitOk;
    }
    if (!stats_in.empty()) {
        ToneStats shot;
        for (const auto& f : stats_in) {
            std::ifstream in(f);
            if (!in)
                tool.fail(f, "cannot read the statistics file");
            std::stringstream ss;
            ss << in.rdbuf();
            ToneStats one;
            if (!one.from_json(ss.str(), err))
                tool.fail(f, err);
            shot.merge(one);
        }
        if (tone_needs_fovea(p.op) && shot.fovea_hist.empty())
            tool.fail(stats_in[0], "has no ward97 histogram (written by an older --stats-out?)");
        stats = shot;
    }
    if (tool.verbose())
        std::fprintf(stderr,
                     "hdrtonemap: %s: %lld pixels, log-average %.6g cd/m^2 (Yr %.6g), "
                     "min %.6g, max %.6g cd/m^2, key %.3g, luminance %.6f R + %.6f G + %.6f B\n",
                     tone_op_name(p.op), (long long)stats.count, stats.log_average(),
                     stats.log_average() / p.common.scene_nits, stats.ymin, stats.ymax, p.reinhard02.key, w[0],
                     w[1], w[2]);
    std::vector<float> scale = tone_scale(L, stats, p, tool.threads());
    tool.mark(std::string("operator ") + tone_op_name(p.op));
    apply_tone_scale(img, L, scale, p.common.saturation, tool.threads());
    tool.mark("apply");
    tool.write_output(img);
    return kExitOk;
}
