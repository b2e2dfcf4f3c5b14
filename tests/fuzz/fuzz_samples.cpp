// The sample stream (lib/samples.cpp, docs/samples.md): headers, text and
// binary records, several frames; the records of small frames are also
// binned into a film, as hdrfilter does.
#include "fuzz_util.h"
#include "hdrfilm/film.h"
#include "hdrfilm/samples.h"

#include <cmath>
#include <memory>

using namespace hdrfilm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    static std::unique_ptr<Filter> filter = [] {
        std::string err;
        FilterParams p;
        p.name = "mitchell";
        return Filter::create(p, err);
    }();
    SampleReader r;
    std::string err;
    if (!r.open(fuzz::eof_fd(), std::string(reinterpret_cast<const char*>(data), size), err)) {
        FUZZ_CHECK(!err.empty() && err.find('\n') == std::string::npos);
        return 0;
    }
    bool more = true;
    for (int frames = 0; more && frames < 64; ++frames) {
        const SampleHeader& h = r.header();
        FUZZ_CHECK(h.width > 0 && h.height > 0 && !h.channels.empty());
        // Bin small frames (a few pixels, few channels) as hdrfilter does.
        Film film;
        FilmParams fp;
        fp.xres = h.width, fp.yres = h.height;
        const bool bin = int64_t(h.width) * h.height <= 4096
                         && film.init(fp, *filter, int(h.channels.size()), h.alpha_channel(), err);
        std::vector<float> rec;
        size_t got = 0;
        do {
            rec.clear();
            if (!r.read(rec, 1024, got, err)) {
                FUZZ_CHECK(!err.empty() && err.find('\n') == std::string::npos);
                return 0;
            }
            FUZZ_CHECK(rec.size() == got * size_t(h.record_floats()));
            if (bin && got)
                film.add_samples(rec.data(), got, 1);
        } while (got);
        if (bin) {
            OIIO::ImageBuf img = film.image(h.channels);
            const float* px = static_cast<const float*>(img.localpixels());
            for (size_t i = 0; px && i < img.spec().image_pixels() * img.nchannels(); ++i)
                FUZZ_CHECK(std::isfinite(px[i]));
        }
        if (!r.next_frame(more, err)) {
            FUZZ_CHECK(!err.empty() && err.find('\n') == std::string::npos);
            return 0;
        }
    }
    return 0;
}
