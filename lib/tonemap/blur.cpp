// Gaussian blur and bilateral filter: the filters of the local operators
// (highcontrast, reinhard02-local, durand02), each with an exact reference
// and faster approximations whose error bench/bench_tonemap prints.
#include "hdrfilm/parallel.h"
#include "operators.h"

#include <OpenImageIO/parallel.h>

#include <vector>

namespace hdrfilm {

using namespace OIIO;

namespace {

inline int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

// Direct separable convolution with a normalised Gaussian to `radius`.
void blur_direct(const float* src, float* dst, int w, int h, double sigma, int radius, int nthreads)
{
    std::vector<double> k(2 * radius + 1);
    double sum = 0;
    for (int i = -radius; i <= radius; ++i)
        sum += k[i + radius] = std::exp(-0.5 * i * i / (sigma * sigma));
    for (double& v : k)
        v /= sum;
    std::vector<float> tmp(size_t(w) * h);
    parallel_for(int64_t(0), int64_t(h), [&](int64_t y) {
        const float* row = src + size_t(y) * w;
        float* out = &tmp[size_t(y) * w];
        for (int x = 0; x < w; ++x) {
            double acc = 0;
            for (int i = -radius; i <= radius; ++i)
                acc += k[i + radius] * row[clampi(x + i, 0, w - 1)];
            out[x] = float(acc);
        }
    }, coarse(nthreads));
    parallel_for(int64_t(0), int64_t(h), [&](int64_t y) {
        std::vector<double> acc(w, 0.0);
        for (int i = -radius; i <= radius; ++i) {
            const float* row = &tmp[size_t(clampi(int(y) + i, 0, h - 1)) * w];
            const double kv = k[i + radius];
            for (int x = 0; x < w; ++x)
                acc[x] += kv * row[x];
        }
        float* out = dst + size_t(y) * w;
        for (int x = 0; x < w; ++x)
            out[x] = float(acc[x]);
    }, coarse(nthreads));
}

// Young & van Vliet, "Recursive implementation of the Gaussian filter",
// Signal Processing 44 (1995): a third-order causal and anti-causal pass.
struct YvV {
    double B, b1, b2, b3;  // normalised: b_i / b0
    explicit YvV(double sigma)
    {
        double q = sigma >= 2.5 ? 0.98711 * sigma - 0.96330
                                : 3.97156 - 4.14554 * std::sqrt(1 - 0.26891 * sigma);
        double b0 = 1.57825 + 2.44413 * q + 1.4281 * q * q + 0.422205 * q * q * q;
        b1 = (2.44413 * q + 2.85619 * q * q + 1.26661 * q * q * q) / b0;
        b2 = -(1.4281 * q * q + 1.26661 * q * q * q) / b0;
        b3 = 0.422205 * q * q * q / b0;
        B = 1 - (b1 + b2 + b3);
    }
};

void blur_iir(const float* src, float* dst, int w, int h, double sigma, int nthreads)
{
    const YvV f(sigma);
    std::vector<float> tmp(size_t(w) * h);
    // Rows: each independent.  Edges start in the steady state of the edge
    // value (clamp to edge).
    parallel_for(int64_t(0), int64_t(h), [&](int64_t y) {
        const float* in = src + size_t(y) * w;
        float* out = &tmp[size_t(y) * w];
        std::vector<double> fw(w);
        double p1 = in[0], p2 = in[0], p3 = in[0];
        for (int x = 0; x < w; ++x) {
            double v = f.B * in[x] + f.b1 * p1 + f.b2 * p2 + f.b3 * p3;
            fw[x] = v, p3 = p2, p2 = p1, p1 = v;
        }
        p1 = p2 = p3 = fw[w - 1];
        for (int x = w - 1; x >= 0; --x) {
            double v = f.B * fw[x] + f.b1 * p1 + f.b2 * p2 + f.b3 * p3;
            out[x] = float(v), p3 = p2, p2 = p1, p1 = v;
        }
    }, coarse(nthreads));
    // Columns, a strip of them at a time, row by row (cache-friendly).
    const int64_t strip = 256;
    parallel_for(int64_t(0), (int64_t(w) + strip - 1) / strip, [&](int64_t s) {
        const int x0 = int(s * strip), x1 = std::min(w, int(x0 + strip)), n = x1 - x0;
        std::vector<double> fw(size_t(n) * h);
        std::vector<double> p1(n), p2(n), p3(n);
        for (int i = 0; i < n; ++i)
            p1[i] = p2[i] = p3[i] = tmp[x0 + i];
        for (int y = 0; y < h; ++y) {
            const float* in = &tmp[size_t(y) * w + x0];
            double* o = &fw[size_t(y) * n];
            for (int i = 0; i < n; ++i) {
                double v = f.B * in[i] + f.b1 * p1[i] + f.b2 * p2[i] + f.b3 * p3[i];
                o[i] = v, p3[i] = p2[i], p2[i] = p1[i], p1[i] = v;
            }
        }
        for (int i = 0; i < n; ++i)
            p1[i] = p2[i] = p3[i] = fw[size_t(h - 1) * n + i];
        for (int y = h - 1; y >= 0; --y) {
            const double* in = &fw[size_t(y) * n];
            float* o = dst + size_t(y) * w + x0;
            for (int i = 0; i < n; ++i) {
                double v = f.B * in[i] + f.b1 * p1[i] + f.b2 * p2[i] + f.b3 * p3[i];
                o[i] = float(v), p3[i] = p2[i], p2[i] = p1[i], p1[i] = v;
            }
        }
    }, coarse(nthreads));
}

}  // namespace

void gaussian_blur(const float* src, float* dst, int w, int h, double sigma, Accuracy acc,
                   int nthreads)
{
    if (!(sigma > 0.05)) {
        std::copy(src, src + size_t(w) * h, dst);
        return;
    }
    if (acc == Accuracy::Exact) {
        blur_direct(src, dst, w, h, sigma, int(std::ceil(4 * sigma)), nthreads);
        return;
    }
    if (acc == Accuracy::Draft && sigma > 4 && w >= 4 && h >= 4) {
        // Half resolution: 2x2 box down, blur at sigma/2, bilinear up.
        const int hw = w / 2, hh = h / 2;
        std::vector<float> small(size_t(hw) * hh), blurred(size_t(hw) * hh);
        for (int y = 0; y < hh; ++y)
            for (int x = 0; x < hw; ++x) {
                const float* r0 = src + size_t(2 * y) * w + 2 * x;
                const float* r1 = r0 + w;
                small[size_t(y) * hw + x] = 0.25f * (r0[0] + r0[1] + r1[0] + r1[1]);
            }
        // The 2x2 box adds variance 1/4 px^2 (full resolution).
        double s2 = std::sqrt(std::max(0.01, sigma * sigma - 0.25)) / 2;
        gaussian_blur(small.data(), blurred.data(), hw, hh, s2, Accuracy::Fast, nthreads);
        parallel_for(int64_t(0), int64_t(h), [&](int64_t y) {
            double fy = std::clamp((y + 0.5) / 2 - 0.5, 0.0, double(hh - 1));
            int y0 = int(fy), y1 = std::min(y0 + 1, hh - 1);
            double ty = fy - y0;
            for (int x = 0; x < w; ++x) {
                double fx = std::clamp((x + 0.5) / 2 - 0.5, 0.0, double(hw - 1));
                int x0 = int(fx), x1 = std::min(x0 + 1, hw - 1);
                double tx = fx - x0;
                const float* a = &blurred[size_t(y0) * hw];
                const float* b = &blurred[size_t(y1) * hw];
                dst[size_t(y) * w + x] = float((1 - ty) * ((1 - tx) * a[x0] + tx * a[x1])
                                               + ty * ((1 - tx) * b[x0] + tx * b[x1]));
            }
        }, coarse(nthreads));
        return;
    }
    if (sigma <= 2)
        blur_direct(src, dst, w, h, sigma, int(std::ceil(3 * sigma)), nthreads);
    else
        blur_iir(src, dst, w, h, sigma, nthreads);
}

void bilateral(const float* src, float* dst, int w, int h, double ss, double sr, Accuracy acc,
               int nthreads)
{
    if (acc == Accuracy::Exact) {
        // The definition: sum over the window to 3 sigma_s, in double.
        const int r = int(std::ceil(3 * ss));
        parallel_for(int64_t(0), int64_t(h), [&](int64_t y) {
            for (int x = 0; x < w; ++x) {
                const double c = src[size_t(y) * w + x];
                double num = 0, den = 0;
                for (int dy = -r; dy <= r; ++dy) {
                    const int yy = int(y) + dy;
                    if (yy < 0 || yy >= h)
                        continue;
                    for (int dx = -r; dx <= r; ++dx) {
                        const int xx = x + dx;
                        if (xx < 0 || xx >= w)
                            continue;
                        const double v = src[size_t(yy) * w + xx];
                        const double d = v - c;
                        const double wt = std::exp(-0.5 * (dx * dx + dy * dy) / (ss * ss)
                                                   - 0.5 * d * d / (sr * sr));
                        num += wt * v, den += wt;
                    }
                }
                dst[size_t(y) * w + x] = float(num / den);
            }
        }, coarse(nthreads));
        return;
    }
    // Bilateral grid (Paris & Durand 2006): splat (v, 1) into a coarse
    // (x, y, value) grid with trilinear weights, blur it with a Gaussian
    // of sigma_s and sigma_r, slice it trilinearly.
    const double cs = acc == Accuracy::Draft ? ss : ss / 2;
    const double cr = acc == Accuracy::Draft ? sr : sr / 2;
    float vmin = src[0], vmax = src[0];
    for (size_t i = 0; i < size_t(w) * h; ++i)
        vmin = std::min(vmin, src[i]), vmax = std::max(vmax, src[i]);
    const int pad = 3;
    const int gx = int((w - 1) / cs) + 1 + 2 * pad, gy = int((h - 1) / cs) + 1 + 2 * pad;
    const int gz = int((vmax - vmin) / cr) + 1 + 2 * pad;
    const size_t gn = size_t(gx) * gy * gz;
    std::vector<double> num(gn, 0.0), den(gn, 0.0);
    auto at = [&](int x, int y, int z) { return (size_t(z) * gy + y) * gx + x; };
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double v = src[size_t(y) * w + x];
            const double fx = x / cs + pad, fy = y / cs + pad, fz = (v - vmin) / cr + pad;
            const int ix = int(fx), iy = int(fy), iz = int(fz);
            const double tx = fx - ix, ty = fy - iy, tz = fz - iz;
            for (int k = 0; k < 8; ++k) {
                const double wt = ((k & 1) ? tx : 1 - tx) * ((k & 2) ? ty : 1 - ty)
                                  * ((k & 4) ? tz : 1 - tz);
                const size_t i = at(ix + (k & 1), iy + ((k >> 1) & 1), iz + ((k >> 2) & 1));
                num[i] += wt * v, den[i] += wt;
            }
        }
    // Separable Gaussian blur of both grids: sigma in cells.
    auto blur_axis = [&](std::vector<double>& g, int axis, double sigma) {
        const int r = int(std::ceil(3 * sigma));
        std::vector<double> k(2 * r + 1);
        for (int i = -r; i <= r; ++i)
            k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
        const int n = axis == 0 ? gx : axis == 1 ? gy : gz;
        const size_t stride = axis == 0 ? 1 : axis == 1 ? size_t(gx) : size_t(gx) * gy;
        std::vector<double> out(g.size(), 0.0);
        parallel_for(int64_t(0), int64_t(gz), [&](int64_t z) {
            std::vector<double> line(n);
            for (int b = 0; b < gy; ++b)
                for (int a = 0; a < gx; ++a) {
                    // Visit each line along `axis` once, from its start.
                    int coord = axis == 0 ? a : axis == 1 ? b : int(z);
                    if (coord != 0)
                        continue;
                    const size_t base = at(a, b, int(z));
                    for (int i = 0; i < n; ++i)
                        line[i] = g[base + i * stride];
                    for (int i = 0; i < n; ++i) {
                        double acc = 0;
                        for (int j = -r; j <= r; ++j)
                            if (i + j >= 0 && i + j < n)
                                acc += k[j + r] * line[i + j];
                        out[base + i * stride] = acc;
                    }
                }
        }, coarse(axis == 2 ? 1 : nthreads));
        g.swap(out);
    };
    for (auto* g : {&num, &den}) {
        blur_axis(*g, 0, ss / cs);
        blur_axis(*g, 1, ss / cs);
        blur_axis(*g, 2, sr / cr);
    }
    parallel_for(int64_t(0), int64_t(h), [&](int64_t y) {
        for (int x = 0; x < w; ++x) {
            const double v = src[size_t(y) * w + x];
            const double fx = x / cs + pad, fy = double(y) / cs + pad, fz = (v - vmin) / cr + pad;
            const int ix = int(fx), iy = int(fy), iz = int(fz);
            const double tx = fx - ix, ty = fy - iy, tz = fz - iz;
            double n = 0, d = 0;
            for (int k = 0; k < 8; ++k) {
                const double wt = ((k & 1) ? tx : 1 - tx) * ((k & 2) ? ty : 1 - ty)
                                  * ((k & 4) ? tz : 1 - tz);
                const size_t i = at(ix + (k & 1), iy + ((k >> 1) & 1), iz + ((k >> 2) & 1));
                n += wt * num[i], d += wt * den[i];
            }
            dst[size_t(y) * w + x] = d > 0 ? float(n / d) : float(v);
        }
    }, coarse(nthreads));
}

}  // namespace hdrfilm
