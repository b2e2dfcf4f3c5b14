// hdrfilter: pbrt's ImageFilm as a process -- reconstructs an image from a
// renderer's sample stream or a supersampled image.  The algorithms are
// lib/film_frames.cpp (the frames), lib/film.cpp,
// lib/filters.cpp and lib/samples.cpp.
#include "hdrfilm/film_frames.h"
#include "hdrfilm/options.h"
#include "hdrfilm/tool.h"

#include <cstdio>

using namespace hdrfilm;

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
    tool.choice_arg("--normalize", "MODE", &film_p.normalize, kNormalizeModes)
        .help("stable (default): where negative lobes cancel (sum w below 0.3 of its 3x3 neighbourhood's), blend towards its neighbourhood's robust estimate; pbrt: plain sum w L / sum w");
    tool.num_arg("--write-every", "N", &every, 1, 9.2e18).help("Stream: rewrite OUTPUT every N samples (a file)");
    ap.arg("--to %s:COLORSPACE", &to).help("Convert the result, e.g. to CIE-XYZ-D65 (pbrt's XYZ output)");
    tool.list_values("--filter", Filter::names());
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
    FilmFramesParams p;
    p.to = to;
    p.extent = extent;
    p.every = every;
    if (!resolution.empty() && !parse_resolution(resolution, p.xres, p.yres))
        tool.usage_error("--resolution: '" + resolution + "' is not WxH");
    if (every && tool.output() == "-")
        tool.usage_error("--write-every rewrites a file: give -o FILE");
    if (!to.empty())  // before the input: a renderer's stream may take hours
        tool.colorspace_arg("--to", to);
    FilmFrames(tool, film_p, *f, p).run();
    return kExitOk;
}
