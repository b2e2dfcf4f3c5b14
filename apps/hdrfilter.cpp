// hdrfilter: pbrt's ImageFilm as a process -- reconstructs an image from a
// renderer's sample stream or a supersampled image.  The algorithms are
// lib/film.cpp, lib/filters.cpp and lib/samples.cpp.
#include "hdrfilm/color.h"
#include "hdrfilm/film.h"
#include "hdrfilm/options.h"
#include "hdrfilm/samples.h"
#include "hdrfilm/sequence.h"
#include "hdrfilm/tool.h"

#include <OpenImageIO/strutil.h>

#include <cstdio>

using namespace hdrfilm;
using OIIO::Strutil::fmt::format;

int main(int argc, const char** argv)
{
    Tool tool("hdrfilter", "reconstruct an image from samples with pbrt's film and filters",
              "renderer | hdrfilter --filter mitchell -o render.exr;  hdrfilter big.exr --resolution 1920x1080 | hdrgamma | hdrdither -o f.png");
    FilterParams fp;
    FilmParams film_p;
    std::string resolution, crop, to;
    double width = -1;
    int64_t every = 0;
    bool extent = false;
    auto& ap = tool.args();
    ap.separator("hdrfilter options (INPUT: a sample stream, HDRSAMPLES 1, or an image):");
    ap.arg("--filter %s:NAME", &fp.name)
        .help("box (default), triangle, gaussian, mitchell, sinc (pbrt-v1 Lanczos), lanczos (pbrt-v3), oiio:NAME");
    tool.num_arg("--width", "W", &width, 1e-3, 64).help("Filter radius in pixels, both axes (pbrt's defaults: box 0.5, sinc/lanczos 4, others 2)");
    tool.num_arg("--xwidth", "W", &fp.xwidth, 1e-3, 64).help("Filter radius in x");
    tool.num_arg("--ywidth", "W", &fp.ywidth, 1e-3, 64).help("Filter radius in y");
    tool.num_arg("--alpha", "A", &fp.alpha, 1e-6, 1e6).help("gaussian falloff (default 2)");
    tool.num_arg("--B", "B", &fp.B, -10, 10).help("mitchell B (default 1/3)");
    tool.num_arg("--C", "C", &fp.C, -10, 10).help("mitchell C (default 1/3)");
    tool.num_arg("--tau", "T", &fp.tau, 1e-3, 100).help("sinc, lanczos: tau (default 3)");
    tool.num_arg("--table", "N", &film_p.table, 0, 4096).help("Filter table N x N (default 16, pbrt's); 0 evaluates exactly");
    ap.arg("--resolution %s:WxH", &resolution).help("Image input: output size (default the input's)");
    ap.arg("--crop %s:X0,X1,Y0,Y1", &crop).help("Crop window in NDC (pbrt's rule); data window = crop");
    ap.arg("--extent", &extent).help("Print the sample extent 'x0 x1 y0 y1' a renderer must cover, and exit");
    ap.arg("--keep-negative", &film_p.keep_negative).help("Keep negative pixels (pbrt clamps them to 0)");
    ap.arg("--straight-alpha", &film_p.straight_alpha).help("Do not premultiply by alpha (pbrt does)");
    tool.num_arg("--write-every", "N", &every, 1, 9.2e18).help("Stream: rewrite OUTPUT every N samples (a file)");
    ap.arg("--to %s:COLORSPACE", &to).help("Convert the result, e.g. to CIE-XYZ-D65 (pbrt's XYZ output)");
    tool.parse(argc, argv);
    if (width > 0 && !tool.given("--xwidth"))
        fp.xwidth = width;
    if (width > 0 && !tool.given("--ywidth"))
        fp.ywidth = width;
    std::string err;
    auto f = Filter::create(fp, err);
    if (!f)
        tool.usage_error("--filter: " + err);
    if (!crop.empty() && !parse_crop(crop, film_p.crop, err))
        tool.usage_error("--crop: " + err);
    int rw = 0, rh = 0;
    if (!resolution.empty() && !parse_resolution(resolution, rw, rh))
        tool.usage_error("--resolution: '" + resolution + "' is not WxH");
    if (every && tool.output() == "-")
        tool.usage_error("--write-every rewrites a file: give -o FILE");

    // A film for each frame; its image in --to's colour space.
    FrameFilm ff(film_p, *f);
    std::string label, vlabel;  // vlabel: "frame 2: " in -v lines
    auto start = [&](int xres, int yres, const std::vector<std::string>& ch, int alpha,
                     const std::string& cs) {
        if (!ff.start(xres, yres, ch, alpha, cs, tool.max_pixels(), err))
            tool.fail(label, err);
        if (extent) {
            SampleExtent e = ff.film().sample_extent();
            std::printf("%d %d %d %d\n", e.x0, e.x1, e.y0, e.y1);
            std::fflush(stdout);
            std::_Exit(kExitOk);  // perhaps within the frame loop, its reader waiting
        }
    };
    auto result = [&](const OIIO::ImageSpec* source, bool report) {
        OIIO::ImageBuf img;
        int64_t zero_weight = 0;
        if (!ff.image(img, tool.colors(), to, source, tool.threads(), err, &zero_weight))
            tool.fail(label, err);
        if (report && !ff.warning().empty())
            tool.warn(label + ": " + ff.warning());
        if (report && tool.verbose())
            std::fprintf(stderr, "hdrfilter: %s%s\n", vlabel.c_str(), ff.summary(zero_weight).c_str());
        return img;
    };
    // An image (or a sequence): each pixel a sample at its centre, mapped
    // into the output raster.
    auto filter_image = [&](Frame& fr) {
        const OIIO::ImageSpec& s = fr.image.spec();
        label = fr.label;
        start(rw ? rw : s.width, rh ? rh : s.height, s.channelnames, s.alpha_channel,
              s.get_string_attribute("oiio:ColorSpace", kDefaultColorSpace));
        ff.film().add_image(fr.image, tool.threads());
        tool.mark(format("{} samples", ff.film().samples()));
        fr.image = result(&fr.image.spec(), true);
    };

    const std::string& in = tool.input();
    SniffedInput input;
    if (tool.inputs().size() > 1 || has_frame_pattern(in)) {
        tool.run(filter_image);
        return kExitOk;
    }
    if (!sniff_input(in, input, err))
        tool.fail(in, err);
    if (!input.samples) {
        if (in != "-") {
            input.close();
            tool.run(filter_image);
        } else {
            tool.run(filter_image, {}, input.fd, input.head);
        }
        return kExitOk;
    }

    // A sample stream: each frame's film written when its records end.
    if (!resolution.empty())
        tool.usage_error("--resolution is for image input: a sample stream gives its own");
    SampleReader reader;
    if (!reader.open(input.fd, input.head, err))
        tool.fail(in, err);
    const bool one_file = tool.output() != "-" && !tool.output_is_pattern();
    for (bool more = true; more;) {
        const SampleHeader& h = reader.header();
        Frame fr;
        fr.index = reader.frame_index();
        fr.number = h.frame;
        fr.numbered = fr.index > 1 || h.samples >= 0;
        fr.label = label = fr.index > 1 ? format("{} (frame {})", in, fr.index) : in;
        vlabel = reader.frame_label();
        start(h.width, h.height, h.channels, h.alpha_channel(), h.colorspace);
        if (!add_frame(reader, ff.film(), tool.threads(), err, every,
                       [&] { tool.write_output(result(nullptr, false)); }))
            tool.fail(in, err);
        tool.mark(format("{}{} samples", vlabel, ff.film().samples()));
        fr.image = result(nullptr, true);
        if (!one_file)  // written now, while the renderer may still be rendering the next
            tool.emit(std::move(fr));
        if (!reader.next_frame(more, err))
            tool.fail(in, err);
        if (more && one_file)  // refused before anything is written
            tool.usage_error(format("several frames to one file '{}': give -o a frame pattern "
                                    "(out.#.exr) or - (several frames, one stream)", tool.output()));
        if (one_file)
            tool.emit(std::move(fr));
    }
    tool.finish();
    return kExitOk;
}
