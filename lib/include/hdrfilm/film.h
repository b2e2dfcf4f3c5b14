// pbrt's ImageFilm (hdrfilter): samples reconstructed into pixels,
//   I(x, y) = sum f(x - xi, y - yi) L(xi, yi) / sum f(x - xi, y - yi),
// with pbrt's filter table, footprint, crop window and sample extent; and,
// by default, a stable normalisation where a negative-lobed filter's weight
// sum is ill-conditioned (Film::image, docs/samples.md).
#pragma once

#include "hdrfilm/color.h"
#include "hdrfilm/filters.h"
#include "hdrfilm/names.h"

#include <OpenImageIO/imagebuf.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hdrfilm {

/// How a pixel's weighted sum becomes its value (--normalize).
enum class Normalize {
    /// pbrt's sum w L / sum w, except where the pixel's weight sum collapses
    /// against its neighbours' (a negative-lobed filter's weights
    /// cancelling): there the pixel blends towards the film reconstructed
    /// with a wider filter, the 3 x 3 binomial mean of the neighbouring
    /// pixels' sums (the "neighbourhood fallback", Film::image).
    Stable,
    Pbrt,  ///< pbrt's plain division everywhere
};
inline constexpr Name<Normalize> kNormalizeModes[] = {{Normalize::Stable, "stable"},
                                                     {Normalize::Pbrt, "pbrt"}};

struct FilmParams {
    int xres = 0, yres = 0;
    double crop[4] = {0, 1, 0, 1};  ///< x0, x1, y0, y1 in NDC
    int table = 16;                 ///< pbrt's N x N table over a quadrant; 0 = exact
    bool keep_negative = false;     ///< pbrt clamps negative pixels to 0
    bool straight_alpha = false;    ///< pbrt premultiplies by alpha
    Normalize normalize = Normalize::Stable;
    /// Stable: a pixel is ill-conditioned where its weight sum is below
    /// kappa times its neighbourhood's (Film::image; chosen by measurement:
    /// bench_lowspp kappa, docs/samples.md).
    double kappa = 0.3;
};

/// The sample extent a renderer must cover (pbrt-v2's GetSampleExtent):
/// x in [x0, x1), y in [y0, y1).
struct SampleExtent {
    int x0, x1, y0, y1;
};

class Film {
public:
    /// `nch` channels per sample, `alpha` the alpha channel's index or -1.
    /// An empty film; init() again starts a new one (a frame).
    bool init(const FilmParams& p, const Filter& f, int nch, int alpha, std::string& err);

    // pbrt's crop rule: start ceil(W x0), count max(1, ceil(W x1) - start).
    int x_start() const { return m_x0; }
    int y_start() const { return m_y0; }
    int x_count() const { return m_nx; }
    int y_count() const { return m_ny; }
    SampleExtent sample_extent() const;

    /// Adds `n` records of (x, y, c_1 .. c_nch): sorted by 32 x 32 tiles in
    /// parallel (a stable counting sort), then added in parallel by bands
    /// of tile columns cut so that each holds about as many records: each
    /// thread writes only its columns, so no locks, and each pixel sums the
    /// records tile by tile, each tile's in stream order, whatever the
    /// thread count (bit for bit the same image).
    void add_samples(const float* records, size_t n, int nthreads = 0);
    /// How many records a batch given to add_samples should hold (as
    /// add_frame reads them): enough that binning pays, few enough that
    /// the batch and its sorted copy (2 (nch + 2) floats a record) stay
    /// within 1/16 of pbrt's sums (nch + 1 floats a pixel) -- from 2^18 to
    /// 2^20 records.
    size_t batch_records() const;

    /// Adds an image's pixels as samples: pixel (i, j) of a w x h image of
    /// `nch` floats (rows `w nch` apart) at ((i + 0.5) sx, (j + 0.5) sy).
    /// Each band reads only the rows that reach it.
    void add_image(const float* pixels, int w, int h, double sx, double sy, int nthreads = 0);
    /// The same for an image of float pixels in memory, mapped onto the
    /// whole film: sx = xres / width, sy = yres / height (resampling).
    void add_image(const OIIO::ImageBuf& src, int nthreads = 0);

    /// The image: sum w L / sum w per pixel; data window the crop, display
    /// window the full resolution.  Channel names as given.  `zero_weight`,
    /// if given, receives the number of pixels whose |sum w| was below the
    /// threshold (set to 0); `stabilized` the number that Normalize::Stable
    /// treated (blended towards its neighbourhood).
    ///
    /// Normalize::Stable ("neighbourhood fallback"), from pbrt's sums alone
    /// (S = sum w L per channel, W = sum w): with k the 3 x 3 binomial
    /// kernel [1 2 1]^T [1 2 1] / 16 over the pixel and its neighbours (those
    /// inside the film, k renormalised at its edges),
    ///   Wn = (k * W) / (k * 1),  r = W / Wn,
    ///   I = (1 - t) S / W + t Q,
    ///   t = smoothstep((kappa - r) / (kappa / 2)) (0 for r >= kappa, 1 for r <= kappa / 2),
    /// and Q the neighbourhood's robust estimate: (sum k rho S) / (sum k rho
    /// W), each neighbour's sums weighted by rho, how near its own value
    /// lies to the neighbourhood's median (so that a neighbour across an
    /// edge, or whose footprint holds a light the pixel's does not, is left
    /// out; rho = 1 everywhere gives the film with the filter k * f), and
    /// blended towards the plain (k * S) / (k * W) where the agreeing
    /// neighbours hold too little of the weight (Film::make_image gives the
    /// formulas).  Q is checked in turn: with the 5 x 5 binomial k2 = k * k,
    /// r1 = Wn / Wn2 gives t1, and Q blends towards the 5 x 5 estimate made
    /// the same way where the 3 x 3 sums collapse too.  r is about 1 where
    /// the samples are uniform and falls to 0 (or below) where the pixel's
    /// weights cancel.  Continuous in the samples; where r >= kappa the
    /// pixel is computed as Normalize::Pbrt computes it, bit for bit.  Where
    /// add_image() was the film's only input, each pixel's own conditioning
    /// c = |sum w| / sum |w| is known from the input's grid, and t is
    /// multiplied by smoothstep((kappa - c) / (kappa / 2)): a pixel whose
    /// weights do not cancel keeps pbrt's division at any resampling
    /// factor.  The accumulation is pbrt's, unchanged (nch + 1 floats a
    /// pixel).
    /// Rows are converted by `nthreads` threads (0: all), block by block;
    /// the image is the same for any count.
    OIIO::ImageBuf image(const std::vector<std::string>& names, int64_t* zero_weight = nullptr,
                         int64_t* stabilized = nullptr, int nthreads = 0) const;
    /// The same, the last time: the film's memory is given back as its
    /// rows are converted (peak: the film, not the film and its image), and
    /// the film is empty after (init() starts it again).
    OIIO::ImageBuf take_image(const std::vector<std::string>& names, int64_t* zero_weight = nullptr,
                              int64_t* stabilized = nullptr, int nthreads = 0);

    int64_t samples() const { return m_samples; }
    int64_t outside() const { return m_outside; }     ///< footprint misses the film
    int64_t nonfinite() const { return m_nonfinite; } ///< NaN/Inf position or value
    /// |sum w| below this (times the filter's peak) gives a 0 pixel.
    static constexpr double kMinWeight = 1e-6;
    /// Whether image() applies the stable normalisation (Normalize::Stable
    /// and a filter with negative values); the accumulation is the same.
    bool stable() const { return m_stable; }
    /// Bytes per pixel of the accumulation: pbrt's sums, nch + 1 floats,
    /// whatever the normalisation and filter.
    static double bytes_per_pixel(int nch) { return 4.0 * (nch + 1); }
    /// Whether `f` (as tabulated by `table`, or exactly for 0) has negative values.
    static bool has_negative_lobes(const Filter& f, int table);
    /// The data channels (channels.h: neither colour nor alpha): filtered
    /// as every channel, but neither clamped at 0 nor premultiplied by
    /// alpha, so a depth or a normal stays what it was.  After init().
    void set_data_channels(const std::vector<int>& data);
    /// Samples whose colour is already premultiplied by their alpha (the
    /// pixels of an image, as OIIO reads them): the image's colour is not
    /// multiplied by alpha again.  Until the next init().
    void set_premultiplied_samples(bool on) { m_premultiplied = on; }

private:
    int bands(int nthreads) const;  // bands of rows, one per thread
    // Adds the records to columns [xb0, xb1) of rows [yb0, yb1), skipping
    // those that miss them; `validate`: skip NaN/Inf (add_samples drops and
    // counts them while binning), returning how many were.  add_records
    // picks add_band's instance for the channel count.
    size_t add_records(const float* rec, size_t n, int xb0, int xb1, int yb0, int yb1, bool validate);
    template<int NCH>
    size_t add_band(const float* rec, size_t n, int xb0, int xb1, int yb0, int yb1, bool validate);
    FilmParams m_p;
    const Filter* m_f = nullptr;
    int m_nch = 0, m_alpha = -1;
    std::vector<char> m_data;  // per channel: a data channel
    bool m_premultiplied = false;
    int m_x0 = 0, m_y0 = 0, m_nx = 0, m_ny = 0;
    float m_xw = 0, m_yw = 0;
    double m_peak = 1;
    std::vector<float> m_table;  // N x N, entry (x, y) = f((x+.5) xw/N, (y+.5) yw/N)
    // image(); with `give_back` (take_image), its blocks freed as converted.
    OIIO::ImageBuf make_image(const std::vector<std::string>& names, int64_t* zero_weight,
                              int64_t* stabilized, std::vector<std::vector<float>>* give_back,
                              int nthreads) const;
    // Per pixel: nch values, then the weight sum (pbrt's sums): m_ps =
    // nch + 1 floats a pixel, in blocks of kBlockRows rows.
    static constexpr int kBlockRows = 64;
    bool m_stable = false;
    int m_ps = 0;
    std::vector<std::vector<float>> m_acc;
    float* acc_row(int y) { return &m_acc[y / kBlockRows][size_t(y % kBlockRows) * m_nx * m_ps]; }
    const float* acc_row(int y) const { return &m_acc[y / kBlockRows][size_t(y % kBlockRows) * m_nx * m_ps]; }
    int64_t m_samples = 0, m_outside = 0, m_nonfinite = 0;
    // add_samples' binning buffers, kept from batch to batch; released by
    // take_image (and init): per part of a batch, its count of records per
    // tile; the records sorted by tile.
    std::vector<size_t> m_hist;
    std::unique_ptr<uint32_t[]> m_keys;  // each record's tile
    size_t m_keys_size = 0;
    std::unique_ptr<float[]> m_sorted;
    size_t m_sorted_size = 0;
    void release_batch();
    // The grid of add_image's samples, where it is the film's only input
    // (w > 0; 0: none yet; -1: samples too): make_image's image-mode test.
    int m_grid_w = 0, m_grid_h = 0;
    double m_grid_sx = 0, m_grid_sy = 0;
};

/// Parses --crop's "X0,X1,Y0,Y1" (NDC, 0 <= X0 < X1 <= 1, likewise Y)
/// into `crop`; false and a one-line `err` otherwise.
bool parse_crop(const std::string& text, double crop[4], std::string& err);

/// hdrfilter's frame: a Film set up for one frame of the run (its size,
/// channels and colour space), and the image it makes, in the colour space
/// asked for.  One object serves every frame of a stream.
class FrameFilm {
public:
    FrameFilm(const FilmParams& p, const Filter& f) : m_p(p), m_f(&f) {}

    /// A new, empty film of `xres` x `yres` for these channels (`alpha`
    /// the alpha channel's index or -1) in `colorspace`.  False and `err`
    /// when the frame has more than `max_pixels` pixels or the film refuses it.
    /// `stretch_x` and `stretch_y` (>= 1) widen the filter along each axis
    /// (ScaledFilter): image mode's upsampling factors.
    bool start(int xres, int yres, const std::vector<std::string>& channels, int alpha,
               const std::string& colorspace, int64_t max_pixels, std::string& err,
               double stretch_x = 1, double stretch_y = 1);
    Film& film() { return m_film; }
    /// The filter the current frame's film uses (the run's, or it widened).
    const Filter& filter() const { return m_scaled ? *m_scaled : *m_f; }
    /// --layer: the layer whose channels are colour and alpha (channels.h);
    /// the others are data (Film::set_data_channels).  For later start()s.
    void set_layer(const std::string& layer) { m_layer = layer; }

    /// The film's image tagged with its colour space, converted to `to` (a
    /// colour space of `cfg`) unless `to` is empty; the metadata of `source`,
    /// if given (image input), travels.  `zero_weight`: see Film::image.
    bool image(OIIO::ImageBuf& out, const ColorConfig& cfg, const std::string& to,
               const OIIO::ImageSpec* source, int nthreads, std::string& err,
               int64_t* zero_weight = nullptr, int64_t* stabilized = nullptr) const;
    /// The same for the frame's last image (after its last sample):
    /// Film::take_image, so the film's memory is given back as its image is
    /// made (hdrfilter's peak: about the film, not the film and its image).
    bool take_image(OIIO::ImageBuf& out, const ColorConfig& cfg, const std::string& to,
                    const OIIO::ImageSpec* source, int nthreads, std::string& err,
                    int64_t* zero_weight = nullptr, int64_t* stabilized = nullptr);
    /// The warning a frame's samples deserve ("" for none): NaN/Inf
    /// samples, or every sample outside the film.
    std::string warning() const;
    /// The -v line: samples, skipped ones, the filter and table, empty
    /// pixels, the pixels Normalize::Stable treated.
    std::string summary(int64_t zero_weight, int64_t stabilized = 0) const;

private:
    bool finish(OIIO::ImageBuf& out, const ColorConfig& cfg, const std::string& to,
                const OIIO::ImageSpec* source, int nthreads, std::string& err) const;
    FilmParams m_p;
    const Filter* m_f;
    std::unique_ptr<Filter> m_scaled;  // the frame's widened filter, if any
    Film m_film;
    std::vector<std::string> m_channels;
    std::string m_colorspace;
    std::string m_layer;
};

}  // namespace hdrfilm
