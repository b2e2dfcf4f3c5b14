// hdrfilter's frames: each frame of a run filmed by a FrameFilm (film.h),
// whether it comes as an image (each pixel a sample at its centre, pbrt's
// rule for resampling) or as a renderer's sample stream (samples.h), and
// handed to the tool's frame loop (tool.h).  The app chooses the options;
// this is the one place that turns them into frames.
#pragma once

#include "hdrfilm/film.h"
#include "hdrfilm/samples.h"
#include "hdrfilm/tool.h"

#include <cstdint>
#include <string>

namespace hdrfilm {

struct FilmFramesParams {
    int xres = 0, yres = 0;  ///< image input: the output size (0: the input's)
    std::string to;          ///< the result converted to this colour space ("" none)
    bool extent = false;     ///< print the first frame's sample extent and exit
    int64_t every = 0;       ///< sample streams: rewrite OUTPUT every N samples
};

class FilmFrames {
public:
    FilmFrames(Tool& tool, const FilmParams& fp, const Filter& f, FilmFramesParams p)
        : m_tool(tool), m_ff(fp, f), m_p(std::move(p)) {}

    /// Every frame of the tool's INPUT filmed and written: images through
    /// Tool::run, a sample stream through Tool::run_made.  Exits as the
    /// frame loop does on bad input.
    void run();

private:
    void image_frame(Frame& fr);
    void sample_frame(Frame& fr, SampleReader& reader);
    void start(int xres, int yres, const std::vector<std::string>& channels, int alpha,
               const std::string& colorspace, double stretch_x = 1, double stretch_y = 1);
    OIIO::ImageBuf result(const OIIO::ImageSpec* source, bool report);
    void keep_output(const std::string& path);
    void restore_output();

    Tool& m_tool;
    FrameFilm m_ff;
    FilmFramesParams m_p;
    std::string m_label, m_vlabel;  // the frame's, for messages; "frame 2: " in -v lines
    // --write-every to one plain OUTPUT, for the usage error a second frame
    // makes (restore_output): the file it replaces (m_kept_path), a second
    // name for what it held (m_backup, "" if there was none), the backup's
    // slot for the failure exits to remove (imageio.h hold_pending).
    std::string m_kept_path, m_backup;
    int m_backup_slot = -1;
    bool m_kept = false, m_existed = false, m_rewritten = false;
    void drop_backup();
};

}  // namespace hdrfilm
