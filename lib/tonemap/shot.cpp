// The statistics of a shot's frames (hdrtonemap over a stream or sequence).
#include "hdrfilm/imageio.h"
#include "hdrfilm/sequence.h"
#include "hdrfilm/tonemap.h"

#include <OpenImageIO/strutil.h>

#include <algorithm>

namespace hdrfilm {

bool ShotStats::open(const ToneParams& p, const std::vector<std::string>& stats_in,
                     const std::vector<int>& frames, double adapt_frames,
                     const std::string& stats_out, std::string& bad, std::string& err)
{
    m_p = p;
    m_adapt = adapt_frames;
    m_out = stats_out;
    m_adaptation = ToneAdaptation(std::max(adapt_frames, 1.0));
    m_have_shot = !stats_in.empty();
    if (m_have_shot && adapt_frames > 0) {
        bad.clear();
        err = "--stats-in and --adapt-frames are alternatives; give one";
        return false;
    }
    // Where --stats-out goes, before any image is written (the merged file
    // is written after the last frame).
    if (!stats_out.empty()
        && !check_output_path(has_frame_pattern(stats_out) ? frame_name(stats_out, 1) : stats_out, err)) {
        bad = stats_out;
        err = "cannot write the statistics: " + err;
        return false;
    }
    if (!m_have_shot)
        return true;
    std::vector<SequenceFile> files;  // patterns: st.#.json
    if (!expand_names(stats_in, frames, files, bad, err))
        return false;
    std::vector<std::string> paths;
    for (const auto& f : files)
        paths.push_back(f.path);
    if (!read_stats(paths, m_shot, bad, err))
        return false;
    if (tone_needs_fovea(p.op) && m_shot.fovea_hist.empty()) {
        bad = paths[0];
        err = "has no ward97 histogram (written by an older --stats-out?)";
        return false;
    }
    return true;
}

bool ShotStats::frame(const OIIO::ImageBuf& img, const float w[3], int number, bool verbose,
                      ToneStats& out, Luminance& L, std::string& bad, std::string& err,
                      int nthreads)
{
    L = Luminance();
    // The frame's own statistics: for --stats-out, for the adaptation, or
    // for the operator when no shot statistics replace them (linear and
    // durand02 use none; -v reports them).
    const bool uses = !(m_p.op == ToneOp::Linear || m_p.op == ToneOp::Durand02);
    out = m_shot;
    if (!m_out.empty() || m_adapt > 0 || (!m_have_shot && (uses || verbose)))
        out = frame_stats(img, w, m_p, !m_out.empty(), nthreads, &L);
    if (has_frame_pattern(m_out)) {
        bad = frame_name(m_out, number);
        if (!write_stats(bad, out, err))
            return false;
    } else if (!m_out.empty()) {
        m_run.merge(out);
    }
    if (m_adapt > 0)
        out = m_adaptation.next(out);
    else if (m_have_shot)
        out = m_shot;
    return true;
}

bool ShotStats::finish(std::string& bad, std::string& err)
{
    bad = m_out;
    return m_out.empty() || has_frame_pattern(m_out) || write_stats(m_out, m_run, err);
}

std::string describe_stats(const ToneParams& p, const ToneStats& s, const float w[3])
{
    return OIIO::Strutil::sprintf(
        "%s: %lld pixels, log-average %.6g cd/m^2 (Yr %.6g), min %.6g, max %.6g cd/m^2, "
        "key %.3g, luminance %.6f R + %.6f G + %.6f B",
        tone_op_name(p.op), (long long)s.count, s.log_average(),
        s.log_average() / p.common.scene_nits, s.ymin, s.ymax, p.reinhard02.key, w[0], w[1],
        w[2]);
}

}  // namespace hdrfilm
