// hdrfilter's frames (film_frames.h).
#include "hdrfilm/film_frames.h"

#include "hdrfilm/color.h"
#include "hdrfilm/imageio.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace hdrfilm {

using OIIO::Strutil::fmt::format;

void FilmFrames::start(int xres, int yres, const std::vector<std::string>& channels, int alpha,
                       const std::string& colorspace, double stretch_x, double stretch_y)
{
    std::string err;
    m_ff.set_layer(m_tool.layer());
    if (!m_ff.start(xres, yres, channels, alpha, colorspace, m_tool.max_pixels(), err, stretch_x,
                    stretch_y))
        m_tool.fail(m_label, err);
    if (m_p.extent) {
        SampleExtent e = m_ff.film().sample_extent();
        std::printf("%d %d %d %d\n", e.x0, e.x1, e.y0, e.y1);
        std::fflush(stdout);
        std::_Exit(kExitOk);  // perhaps within the frame loop, its reader waiting
    }
}

// The film's image in --to's colour space; with `report` (the frame's last),
// its warning and its -v line (not for the images --write-every writes on
// the way).
OIIO::ImageBuf FilmFrames::result(const OIIO::ImageSpec* source, bool report)
{
    OIIO::ImageBuf img;
    int64_t zero_weight = 0, stabilized = 0;
    std::string err;
    // The frame's last image takes the film's memory back as it is made
    // (hdrfilter's peak: the film, not the film and its image).
    const bool ok = report ? m_ff.take_image(img, m_tool.colors(), m_p.to, source,
                                             m_tool.threads(), err, &zero_weight, &stabilized)
                           : m_ff.image(img, m_tool.colors(), m_p.to, source,
                                        m_tool.threads(), err, &zero_weight, &stabilized);
    if (!ok)
        m_tool.fail(m_label, err);
    if (report && !m_ff.warning().empty())
        m_tool.warn(m_label + ": " + m_ff.warning());
    if (report && m_tool.verbose())
        std::fprintf(stderr, "%s: %s%s\n", m_tool.name().c_str(), m_vlabel.c_str(),
                     m_ff.summary(zero_weight, stabilized).c_str());
    return img;
}

// An image (or a frame of a sequence): each pixel a sample at its centre,
// mapped into the output raster.
void FilmFrames::image_frame(Frame& fr)
{
    const OIIO::ImageSpec& s = fr.image.spec();
    m_label = fr.label;
    // The picture is the display window: --resolution (default its size)
    // is the output's display window, and the data window (the pixels
    // there are: a crop, or overscan beyond the display) is scaled with it,
    // its edges rounded to the output's pixels, as oiiotool --resize maps
    // one full window onto the other.  The film is the output's data window.
    const int fw = s.full_width > 0 ? s.full_width : s.width, fh = s.full_height > 0 ? s.full_height : s.height;
    const int xres = m_p.xres ? m_p.xres : fw, yres = m_p.yres ? m_p.yres : fh;
    const double sx = double(xres) / fw, sy = double(yres) / fh;
    auto edge = [](double v) { return int(std::floor(v + 0.5)); };
    const int x0 = edge((s.x - s.full_x) * sx), y0 = edge((s.y - s.full_y) * sy);
    const int nx = std::max(1, edge((s.x - s.full_x + s.width) * sx) - x0);
    const int ny = std::max(1, edge((s.y - s.full_y + s.height) * sy) - y0);
    // Upsampling widens the filter by the factor (ScaledFilter); at 1:1
    // and downsampling it is pbrt's, in the output's pixels.
    start(nx, ny, s.channelnames, s.alpha_channel,
          s.get_string_attribute("oiio:ColorSpace", kDefaultColorSpace), double(nx) / s.width,
          double(ny) / s.height);
    // An image's colour is premultiplied already (OIIO associates alpha
    // on reading): filtered with its alpha, it stays so.
    m_ff.film().set_premultiplied_samples(true);
    m_ff.film().add_image(fr.image, m_tool.threads());
    m_tool.mark(format("{} samples", m_ff.film().samples()));
    const int fx = edge(s.full_x * sx), fy = edge(s.full_y * sy);
    OIIO::ImageBuf img = result(&fr.image.spec(), true);
    const OIIO::ImageSpec& o = img.spec();  // the film's windows: its crop within nx x ny
    img.set_origin(fx + x0 + o.x, fy + y0 + o.y);
    img.set_full(fx, fx + xres, fy, fy + yres, 0, 1);  // (ends exclusive)
    fr.image = std::move(img);
    m_tool.mark("image");
}

// A sample stream's frame: its records added as they arrive, the film
// written when they end.
void FilmFrames::sample_frame(Frame& fr, SampleReader& reader)
{
    const SampleHeader& h = reader.header();
    const std::string& in = m_tool.input();
    fr.index = reader.frame_index();
    fr.number = h.frame;
    fr.numbered = fr.index > 1 || h.samples >= 0;
    fr.label = m_label = fr.index > 1 ? format("{} (frame {})", in, fr.index) : in;
    m_vlabel = reader.frame_label();
    // A colour space the header names must be the config's (the default,
    // hdrfilm's own name, is left to the tools that convert).
    std::string cs = h.colorspace;
    if (cs != SampleHeader().colorspace) {
        cs = m_tool.colors().find(h.colorspace);
        if (cs.empty())
            m_tool.fail(in, format("{}header: unknown colour space '{}' (not in {})", m_vlabel, h.colorspace,
                                   m_tool.colors().path()));
    }
    start(h.width, h.height, h.channels, h.alpha_channel(), cs);
    std::string err;
    // --write-every rewrites the frame's own file (OUTPUT, or its frame's
    // file of a pattern) while the records arrive.
    const std::string out = m_tool.output_for(fr.number);
    if (m_p.every && fr.index == 1 && out != "-" && !m_tool.output_is_pattern())
        keep_output(out);
    if (!add_frame(reader, m_ff.film(), m_tool.threads(), err, m_p.every, [&] {
            m_tool.write_output(result(nullptr, false), {}, out);
            m_rewritten = true;
        }))
        m_tool.fail(in, err);
    m_tool.mark(format("{}{} samples", m_vlabel, m_ff.film().samples()));
    fr.image = result(nullptr, true);
    m_tool.mark(m_vlabel + "image");
}

// The file at `path` as it is before --write-every's first rewrite: a
// second name for it beside it (a hard link), so that restore_output() can
// rename it back, the same file (its contents, mode, owner, times and other
// links); or, if there was none, the rewrites' file to remove.  A device or
// pipe is written straight into, with nothing to put back.
void FilmFrames::keep_output(const std::string& path)
{
    m_kept_path = output_target(path);
    m_kept = true;
    m_existed = false;
    struct stat st;
    if (::stat(m_kept_path.c_str(), &st) != 0)
        return;
    m_existed = true;
    if (!S_ISREG(st.st_mode)) {
        m_kept = false;
        return;
    }
    std::string dir = OIIO::Filesystem::parent_path(m_kept_path);
    if (dir.empty())
        dir = ".";
    for (int i = 0; i < 100 && m_backup.empty(); ++i) {
        const std::string b = format("{}/.{}.kept.{}.{}", dir, OIIO::Filesystem::filename(m_kept_path),
                                     ::getpid(), i);
        if (::link(m_kept_path.c_str(), b.c_str()) == 0) {
            m_backup = b;
            m_backup_slot = hold_pending(b);  // removed by a signal or a failure's exit
        } else if (errno != EEXIST) {
            break;
        }
    }
}

// The second name removed (if there still is one) and its slot given back.
void FilmFrames::drop_backup()
{
    if (!m_backup.empty())
        ::unlink(m_backup.c_str());
    release_pending(m_backup_slot);
    m_backup.clear();
    m_backup_slot = -1;
}

void FilmFrames::restore_output()
{
    m_kept = false;
    if (!m_rewritten) {  // the file is as it was
        drop_backup();
        return;
    }
    if (!m_existed) {
        ::unlink(m_kept_path.c_str());
        return;
    }
    if (m_backup.empty() || ::rename(m_backup.c_str(), m_kept_path.c_str()) != 0) {
        m_tool.warn(m_kept_path + ": cannot put back what it held before --write-every"
                    + (m_backup.empty() ? std::string(" (no second name for it could be made here)")
                                        : ": " + std::string(std::strerror(errno))));
        drop_backup();
        return;
    }
    m_backup.clear();  // (renamed back: no second name left to remove)
    drop_backup();
}

void FilmFrames::run()
{
    // -d, --compression and --quality against the output's format: a usage
    // error before the input is read (a renderer's stream may take hours).
    m_tool.write_options({}, m_tool.output());
    SniffedInput input;
    if (!m_tool.sample_input(input)) {
        // (An image is filmed at once: there is nothing to show on the way.)
        if (m_p.every)
            m_tool.usage_error("--write-every is for sample streams: an image input is filmed at once");
        m_tool.run([&](Frame& fr) { image_frame(fr); });
        return;
    }
    if (m_p.xres)
        m_tool.usage_error("--resolution is for image input: a sample stream gives its own");
    SampleReader reader;
    std::string err;
    if (!reader.open(input.fd, input.head, err))
        m_tool.fail(m_tool.input(), err);
    m_tool.run_made([&](Frame& fr) { sample_frame(fr, reader); },
                    [&] {
                        bool more = false;
                        if (!reader.next_frame(more, err))
                            m_tool.fail(m_tool.input(), err);
                        // A second frame for one plain OUTPUT is a usage
                        // error (run_made's): nothing is to have been written.
                        if (more && m_kept)
                            restore_output();
                        return more;
                    });
    drop_backup();  // the run is done: the rewrites stand
}

}  // namespace hdrfilm
