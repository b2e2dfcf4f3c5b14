// hdrfilter: pbrt's ImageFilm as a process -- reconstructs an image from a
// renderer's sample stream or a supersampled image.  The algorithms are
// lib/film.cpp, lib/filters.cpp and lib/samples.cpp.
#include "hdrfilm/color.h"
#include "hdrfilm/film.h"
#include "hdrfilm/samples.h"
#include "hdrfilm/tool.h"

#include <OpenImageIO/strutil.h>

#include <cstdio>

using namespace hdrfilm;
using OIIO::Strutil::fmt::format;

// An image input: a file through the shared reader; standard input, whose
// first bytes `in` read already, with those bytes put back in front.
static OIIO::ImageBuf read_image(Tool& tool, SniffedInput& in)
{
    if (tool.input() != "-") {
        in.close();
        return tool.read_input();
    }
    ReadOptions ro;
    ro.max_pixels = tool.max_pixels();
    OIIO::ImageBuf img;
    std::string err;
    if (!read_image_from_fd(in.fd, in.head, img, err, ro))
        tool.fail(tool.input(), err);
    tool.mark("read -");
    return tool.finish_input(std::move(img));
}

int main(int argc, const char** argv)
{
    Tool tool("hdrfilter", "reconstruct an image from samples with pbrt's film and filters",
              "renderer | hdrfilter --filter mitchell -o render.exr;  hdrfilter big.exr --resolution 1920x1080 | hdrgamma | hdrdither -o f.png");
    std::string filter = "box", width, xwidth, ywidth, alpha = "2", B = "0.333333333333", C = "0.333333333333";
    std::string tau = "3", table = "16", resolution, crop, write_every, to;
    bool extent = false, keep_negative = false, straight = false;
    auto& ap = tool.args();
    ap.separator("hdrfilter options (INPUT: a sample stream, HDRSAMPLES 1, or an image):");
    ap.arg("--filter %s:NAME", &filter)
        .help("box (default), triangle, gaussian, mitchell, sinc (pbrt-v1 Lanczos), lanczos (pbrt-v3), oiio:NAME");
    ap.arg("--width %s:W", &width).help("Filter radius in pixels, both axes (pbrt's defaults: box 0.5, sinc/lanczos 4, others 2)");
    ap.arg("--xwidth %s:W", &xwidth).help("Filter radius in x");
    ap.arg("--ywidth %s:W", &ywidth).help("Filter radius in y");
    ap.arg("--alpha %s:A", &alpha).help("gaussian falloff (default 2)");
    ap.arg("--B %s:B", &B).help("mitchell B (default 1/3)");
    ap.arg("--C %s:C", &C).help("mitchell C (default 1/3)");
    ap.arg("--tau %s:T", &tau).help("sinc, lanczos: tau (default 3)");
    ap.arg("--table %s:N", &table).help("Filter table N x N (default 16, pbrt's); 0 evaluates exactly");
    ap.arg("--resolution %s:WxH", &resolution).help("Image input: output size (default the input's)");
    ap.arg("--crop %s:X0,X1,Y0,Y1", &crop).help("Crop window in NDC (pbrt's rule); data window = crop");
    ap.arg("--extent", &extent).help("Print the sample extent 'x0 x1 y0 y1' a renderer must cover, and exit");
    ap.arg("--keep-negative", &keep_negative).help("Keep negative pixels (pbrt clamps them to 0)");
    ap.arg("--straight-alpha", &straight).help("Do not premultiply by alpha (pbrt does)");
    ap.arg("--write-every %s:N", &write_every).help("Stream: rewrite OUTPUT every N samples (a file)");
    ap.arg("--to %s:COLORSPACE", &to).help("Convert the result, e.g. to CIE-XYZ-D65 (pbrt's XYZ output)");
    tool.parse(argc, argv);

    FilterParams fp;
    fp.name = filter;
    if (!width.empty())
        fp.xwidth = fp.ywidth = tool.number("--width", width, 1e-3, 64);
    if (!xwidth.empty())
        fp.xwidth = tool.number("--xwidth", xwidth, 1e-3, 64);
    if (!ywidth.empty())
        fp.ywidth = tool.number("--ywidth", ywidth, 1e-3, 64);
    fp.alpha = tool.number("--alpha", alpha, 1e-6, 1e6);
    fp.B = tool.number("--B", B, -10, 10);
    fp.C = tool.number("--C", C, -10, 10);
    fp.tau = tool.number("--tau", tau, 1e-3, 100);
    std::string err;
    auto f = Filter::create(fp, err);
    if (!f)
        tool.usage_error("--filter: " + err);
    FilmParams film_p;
    film_p.table = int(tool.integer("--table", table, 0, 4096));
    film_p.keep_negative = keep_negative;
    film_p.straight_alpha = straight;
    if (!crop.empty() && !parse_crop(crop, film_p.crop, err))
        tool.usage_error("--crop: " + err);
    int rw = 0, rh = 0;
    if (!resolution.empty() && (std::sscanf(resolution.c_str(), "%dx%d", &rw, &rh) != 2 || rw < 1 || rh < 1))
        tool.usage_error("--resolution: '" + resolution + "' is not WxH");
    int64_t every = write_every.empty() ? 0 : tool.integer("--write-every", write_every, 1, INT64_MAX);
    if (every && tool.output() == "-")
        tool.usage_error("--write-every rewrites a file: give -o FILE");

    // The input: a sample stream (by its first bytes) or an image, whose
    // pixels are samples at their centres, mapped into the output raster.
    const std::string& in = tool.input();
    SniffedInput input;
    if (!sniff_input(in, input, err))
        tool.fail(in, err);
    SampleReader reader;
    OIIO::ImageBuf src;
    if (!input.samples) {
        src = read_image(tool, input);
    } else {
        if (!resolution.empty())
            tool.usage_error("--resolution is for image input: a sample stream gives its own");
        if (!reader.open(input.fd, input.head, err))
            tool.fail(in, err);
    }

    // Each frame of the stream (an image is one): a film, its samples, its
    // image.  On standard output each frame is written when its records
    // end; a file holds one.
    const bool to_file = tool.output() != "-";
    for (bool more = true; more;) {
        std::vector<std::string> names;
        int alpha_ch = -1;
        std::string colorspace;
        if (input.samples) {
            const SampleHeader& h = reader.header();
            film_p.xres = h.width, film_p.yres = h.height;
            names = h.channels, alpha_ch = h.alpha_channel(), colorspace = h.colorspace;
        } else {
            const OIIO::ImageSpec& s = src.spec();
            film_p.xres = rw ? rw : s.width, film_p.yres = rh ? rh : s.height;
            names = s.channelnames, alpha_ch = s.alpha_channel;
            colorspace = s.get_string_attribute("oiio:ColorSpace", kDefaultColorSpace);
        }
        // In a stream of several frames, messages name the frame.
        const std::string frame = reader.frame_label();
        if (double(film_p.xres) * film_p.yres > double(tool.max_pixels()))
            tool.fail(in, format("{}resolution {}x{} is more than --max-pixels {}", frame, film_p.xres,
                                 film_p.yres, tool.max_pixels()));
        Film film;
        if (!film.init(film_p, *f, int(names.size()), alpha_ch, err))
            tool.fail(in, frame + err);
        if (extent) {
            SampleExtent e = film.sample_extent();
            std::printf("%d %d %d %d\n", e.x0, e.x1, e.y0, e.y1);
            return kExitOk;
        }

        int64_t zero_weight = 0;
        auto result = [&]() {  // the film's image, in --to's colour space
            OIIO::ImageBuf img = film.image(names, &zero_weight);
            img.specmod().attribute("oiio:ColorSpace", colorspace);
            if (!to.empty()) {
                if (img.nchannels() < 3)
                    tool.fail(in, "--to needs 3 colour channels");
                auto proc = tool.colors().processor(colorspace, to, err);
                if (!proc)
                    tool.fail(in, err);
                apply_processor(img, proc, tool.threads());
                img.specmod().attribute("oiio:ColorSpace", tool.colors().find(to));
            }
            return img;
        };
        if (!input.samples)
            film.add_image(src, tool.threads());
        else if (!add_frame(reader, film, tool.threads(), err, every, [&] { tool.write_output(result()); }))
            tool.fail(in, err);
        tool.mark(format("{}{} samples", frame, film.samples()));
        OIIO::ImageBuf img = result();
        // Samples outside a crop window are normal; all of them outside is not.
        if (film.nonfinite() || (film.samples() > 0 && film.outside() == film.samples()))
            tool.warn(format("{}: {}{} samples outside the film and {} with NaN/Inf skipped", in, frame,
                             film.outside(), film.nonfinite()));
        if (tool.verbose())
            std::fprintf(stderr, "hdrfilter: %s%lld samples (%lld outside the film, %lld NaN/Inf, skipped), "
                                 "%s filter %gx%g, table %d, %lld pixels with no weight (set to 0)\n",
                         frame.c_str(), (long long)film.samples(), (long long)film.outside(),
                         (long long)film.nonfinite(), f->name().c_str(), f->xwidth(), f->ywidth(),
                         film_p.table, (long long)zero_weight);
        if (!to_file)
            tool.write_output(img);
        more = false;
        if (input.samples && !reader.next_frame(more, err))
            tool.fail(in, err);
        if (more && to_file)
            tool.usage_error(format("{} frames or more need a frame pattern in -o, or -o -", reader.frame_index()));
        if (to_file)
            tool.write_output(img);
    }
    return kExitOk;
}
