// Reconstruction filters of pbrt's film (hdrfilter).  Every filter is
// separable, f(x, y) = f(x) f(y), with pbrt's defaults; "width" is pbrt's:
// the filter's radius in pixels, its support [-xwidth, xwidth].
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace hdrfilm {

struct FilterParams {
    std::string name = "box";  ///< box, triangle, gaussian, mitchell, sinc, lanczos, oiio:NAME
    double xwidth = -1, ywidth = -1;  ///< < 0: the filter's default
    double alpha = 2;                 ///< gaussian
    double B = 1.0 / 3, C = 1.0 / 3;  ///< mitchell
    double tau = 3;                   ///< sinc, lanczos
};

class Filter {
public:
    virtual ~Filter() = default;
    double xwidth() const { return m_xw; }
    double ywidth() const { return m_yw; }
    /// f(x, y), x and y in pixels from the sample.
    double eval(double x, double y) const { return fx(x) * fy(y); }
    virtual double fx(double x) const = 0;
    virtual double fy(double y) const = 0;
    const std::string& name() const { return m_name; }

    /// The filter of `p`; nullptr and `err` for an unknown name or a bad width.
    static std::unique_ptr<Filter> create(const FilterParams& p, std::string& err);
    /// The names create() takes: pbrt's filters, then "oiio:NAME" for each of OIIO's.
    static std::vector<std::string> names();

protected:
    double m_xw = 0.5, m_yw = 0.5;
    std::string m_name;
};

/// `f` stretched by sx along x and sy along y: f(x / sx, y / sy), its widths
/// sx and sy times f's.  Image mode's filter when it upsamples: the filter
/// keeps its shape in the input's pixels, as a resampler's does (OIIO's
/// resize widens its filter by the same factor), so that every output pixel
/// is reached by as many input pixels as at 1:1.  `f` must outlive it.
class ScaledFilter final : public Filter {
public:
    ScaledFilter(const Filter& f, double sx, double sy) : m_f(f), m_sx(sx), m_sy(sy)
    {
        m_xw = f.xwidth() * sx, m_yw = f.ywidth() * sy;
        m_name = f.name();
    }
    double fx(double x) const override { return m_f.fx(x / m_sx); }
    double fy(double y) const override { return m_f.fy(y / m_sy); }

private:
    const Filter& m_f;
    double m_sx, m_sy;
};

}  // namespace hdrfilm
