// hdrfilter: pbrt's ImageFilm as a process -- reconstructs an image from a
// renderer's sample stream or a supersampled image.  The algorithms are
// lib/film.cpp, lib/filters.cpp and lib/samples.cpp.
#include "hdrfilm/color.h"
#include "hdrfilm/film.h"
#include "hdrfilm/samples.h"
#include "hdrfilm/tool.h"

#include <OpenImageIO/strutil.h>

#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <unistd.h>

using namespace hdrfilm;
using OIIO::Strutil::fmt::format;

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
    if (!crop.empty()) {
        auto v = OIIO::Strutil::extract_from_list_string<float>(crop, 4, -1.0f);
        if (v.size() != 4 || std::count(crop.begin(), crop.end(), ',') != 3)
            tool.usage_error("--crop: '" + crop + "' is not X0,X1,Y0,Y1");
        for (int i = 0; i < 4; ++i)
            film_p.crop[i] = v[i];
        if (!(v[0] >= 0 && v[0] < v[1] && v[1] <= 1 && v[2] >= 0 && v[2] < v[3] && v[3] <= 1))
            tool.usage_error("--crop: need 0 <= X0 < X1 <= 1 and 0 <= Y0 < Y1 <= 1");
    }
    int rw = 0, rh = 0;
    if (!resolution.empty()) {
        if (std::sscanf(resolution.c_str(), "%dx%d", &rw, &rh) != 2 || rw < 1 || rh < 1)
            tool.usage_error("--resolution: '" + resolution + "' is not WxH");
    }
    int64_t every = write_every.empty() ? 0 : tool.integer("--write-every", write_every, 1, INT64_MAX);
    if (every && tool.output() == "-")
        tool.usage_error("--write-every rewrites a file: give -o FILE");

    // The input: a sample stream (by its first line) or an image.
    const std::string& in = tool.input();
    int fd = 0;
    if (in != "-") {
        fd = ::open(in.c_str(), O_RDONLY);
        if (fd < 0)
            tool.fail(in, errno == ENOENT ? "no such file" : std::strerror(errno));
    } else if (isatty(0)) {
        tool.fail(in, "no input: standard input is a terminal (give a file name, or pipe samples or an image in)");
    }
    std::string head;
    {
        char buf[16];
        while (head.size() < std::strlen(kSampleMagic)) {
            ssize_t n = ::read(fd, buf, std::strlen(kSampleMagic) - head.size());
            if (n <= 0)
                break;
            head.append(buf, size_t(n));
        }
    }
    if (head.empty())
        tool.fail(in, in == "-" ? "empty input (nothing on standard input)" : "empty file");
    const bool stream = head == kSampleMagic;

    std::vector<std::string> names;
    int alpha_ch = -1;
    std::string colorspace = kDefaultColorSpace;
    Film film;
    SampleReader reader;
    OIIO::ImageBuf src;
    if (stream) {
        if (!resolution.empty())
            tool.usage_error("--resolution is for image input: a sample stream gives its own");
        if (!reader.open(fd, head, err))
            tool.fail(in, err);
        const SampleHeader& h = reader.header();
        film_p.xres = h.width, film_p.yres = h.height;
        names = h.channels;
        alpha_ch = h.alpha_channel();
        colorspace = h.colorspace;
    } else {
        // An image: a file through the shared reader; standard input, whose
        // first bytes are read already, with those bytes put back in front.
        if (in != "-") {
            ::close(fd);
            fd = -1;
            src = tool.read_input();
        } else {
            ReadOptions ro;
            ro.max_pixels = tool.max_pixels();
            if (!read_image_from_fd(fd, head, src, err, ro))
                tool.fail(in, err);
            tool.mark("read " + in);
            src = tool.finish_input(std::move(src));
        }
        film_p.xres = rw ? rw : src.spec().width;
        film_p.yres = rh ? rh : src.spec().height;
        names = src.spec().channelnames;
        alpha_ch = src.spec().alpha_channel;
        colorspace = src.spec().get_string_attribute("oiio:ColorSpace", kDefaultColorSpace);
    }
    if (double(film_p.xres) * film_p.yres > double(tool.max_pixels()))
        tool.fail(in, format("resolution {}x{} is more than --max-pixels {}", film_p.xres,
                             film_p.yres, tool.max_pixels()));
    if (!film.init(film_p, *f, int(names.size()), alpha_ch, err))
        tool.fail(in, err);
    if (extent) {
        SampleExtent e = film.sample_extent();
        std::printf("%d %d %d %d\n", e.x0, e.x1, e.y0, e.y1);
        return kExitOk;
    }

    int64_t zero_weight = 0;
    auto result = [&]() {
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

    std::vector<float> batch;
    if (stream) {
        const size_t kBatch = 1 << 20;  // binning wants many samples per batch
        int64_t since_write = 0;
        for (;;) {
            batch.clear();
            size_t got = 0;
            if (!reader.read(batch, kBatch, got, err))
                tool.fail(in, err);
            if (got == 0)
                break;
            film.add_samples(batch.data(), got, tool.threads());
            since_write += int64_t(got);
            if (every && since_write >= every) {
                tool.write_output(result());
                since_write = 0;
            }
        }
    } else {
        // Each pixel a sample at its centre, mapped into the output raster.
        const OIIO::ImageSpec& s = src.spec();
        film.add_image(static_cast<const float*>(src.localpixels()), s.width, s.height,
                       double(film_p.xres) / s.width, double(film_p.yres) / s.height,
                       tool.threads());
    }
    if (fd > 0)
        ::close(fd);
    tool.mark(format("{} samples", film.samples()));
    OIIO::ImageBuf img = result();
    // Samples outside a crop window are normal; all of them outside is not.
    if (film.nonfinite() || (film.samples() > 0 && film.outside() == film.samples()))
        tool.warn(format("{}: {} samples outside the film and {} with NaN/Inf skipped", in,
                         film.outside(), film.nonfinite()));
    if (tool.verbose())
        std::fprintf(stderr, "hdrfilter: %lld samples (%lld outside the film, %lld NaN/Inf, skipped), "
                             "%s filter %gx%g, table %d, %lld pixels with no weight (set to 0)\n",
                     (long long)film.samples(), (long long)film.outside(), (long long)film.nonfinite(),
                     f->name().c_str(), f->xwidth(), f->ywidth(), film_p.table,
                     (long long)zero_weight);
    tool.write_output(img);
    return kExitOk;
}
