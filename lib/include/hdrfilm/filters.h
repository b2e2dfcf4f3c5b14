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

}  // namespace hdrfilm
