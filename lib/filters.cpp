// pbrt's reconstruction filters (pbrt-v1 filters/*.cpp, pbrt-v3's
// LanczosSincFilter), and OIIO's named filters (OIIO's filter.h) for
// --filter oiio:NAME.
#include "hdrfilm/filters.h"

#include <OpenImageIO/filter.h>
#include <OpenImageIO/strutil.h>

#include <cmath>

namespace hdrfilm {

namespace {

constexpr double kPi = 3.14159265358979323846;

// BoxFilter: 1 over the support.
class Box final : public Filter {
public:
    double fx(double x) const override { return std::abs(x) <= m_xw ? 1.0 : 0.0; }
    double fy(double y) const override { return std::abs(y) <= m_yw ? 1.0 : 0.0; }
};

// TriangleFilter: max(0, w - |x|).
class Triangle final : public Filter {
public:
    double fx(double x) const override { return std::max(0.0, m_xw - std::abs(x)); }
    double fy(double y) const override { return std::max(0.0, m_yw - std::abs(y)); }
};

// GaussianFilter: max(0, e^(-alpha x^2) - e^(-alpha w^2)).
class Gaussian final : public Filter {
public:
    explicit Gaussian(double alpha) : m_alpha(alpha) {}
    double fx(double x) const override { return g(x, m_xw); }
    double fy(double y) const override { return g(y, m_yw); }

private:
    double g(double d, double w) const
    {
        return std::max(0.0, std::exp(-m_alpha * d * d) - std::exp(-m_alpha * w * w));
    }
    double m_alpha;
};

// MitchellFilter (Mitchell & Netravali 1988), Mitchell1D(x / w) with
// t = |2 x / w|, as pbrt.
class Mitchell final : public Filter {
public:
    Mitchell(double B, double C) : m_B(B), m_C(C) {}
    double fx(double x) const override { return m1(x / m_xw); }
    double fy(double y) const override { return m1(y / m_yw); }

private:
    double m1(double x) const
    {
        const double t = std::abs(2 * x), B = m_B, C = m_C;
        if (t > 2)
            return 0;
        if (t > 1)
            return ((-B - 6 * C) * t * t * t + (6 * B + 30 * C) * t * t + (-12 * B - 48 * C) * t
                    + (8 * B + 24 * C)) / 6;
        return ((12 - 9 * B - 6 * C) * t * t * t + (-18 + 12 * B + 6 * C) * t * t + (6 - 2 * B)) / 6;
    }
    double m_B, m_C;
};

// pbrt-v1 LanczosSincFilter: on u = |x| / w, sinc(pi u tau) * sinc(pi u).
class SincV1 final : public Filter {
public:
    explicit SincV1(double tau) : m_tau(tau) {}
    double fx(double x) const override { return s(x / m_xw); }
    double fy(double y) const override { return s(y / m_yw); }

private:
    double s(double u) const
    {
        u = std::abs(u);
        if (u < 1e-5)
            return 1;
        if (u > 1)
            return 0;
        u *= kPi;
        return std::sin(u * m_tau) / (u * m_tau) * std::sin(u) / u;
    }
    double m_tau;
};

// pbrt-v3 LanczosSincFilter: WindowedSinc(x) = Sinc(x) Sinc(x / tau) in
// pixels, zeros at the integers.
class Lanczos final : public Filter {
public:
    explicit Lanczos(double tau) : m_tau(tau) {}
    double fx(double x) const override { return ws(x, m_xw); }
    double fy(double y) const override { return ws(y, m_yw); }

private:
    static double sinc(double x)
    {
        x = std::abs(x);
        return x < 1e-5 ? 1.0 : std::sin(kPi * x) / (kPi * x);
    }
    double ws(double x, double r) const
    {
        return std::abs(x) > r ? 0.0 : sinc(x) * sinc(x / m_tau);
    }
    double m_tau;
};

// OIIO's filters: their width is the full support, 2 x pbrt's radius.
class FromOIIO final : public Filter {
public:
    explicit FromOIIO(OIIO::Filter2D* f) : m_f(f) {}
    ~FromOIIO() override { OIIO::Filter2D::destroy(m_f); }
    double fx(double x) const override { return m_f->xfilt(float(x)); }
    double fy(double y) const override { return m_f->yfilt(float(y)); }

private:
    OIIO::Filter2D* m_f;
};

}  // namespace

std::vector<std::string> Filter::names()
{
    std::vector<std::string> n = {"box", "triangle", "gaussian", "mitchell", "sinc", "lanczos"};
    for (int i = 0; i < OIIO::Filter2D::num_filters(); ++i)
        n.push_back(std::string("oiio:") + OIIO::Filter2D::get_filterdesc(i).name);
    return n;
}

std::unique_ptr<Filter> Filter::create(const FilterParams& p, std::string& err)
{
    std::unique_ptr<Filter> f;
    double dw = 2;  // pbrt's default widths
    const std::string& n = p.name;
    if (n == "box") {
        f = std::make_unique<Box>(), dw = 0.5;
    } else if (n == "triangle") {
        f = std::make_unique<Triangle>();
    } else if (n == "gaussian") {
        f = std::make_unique<Gaussian>(p.alpha);
    } else if (n == "mitchell") {
        f = std::make_unique<Mitchell>(p.B, p.C);
    } else if (n == "sinc") {
        f = std::make_unique<SincV1>(p.tau), dw = 4;
    } else if (n == "lanczos") {
        f = std::make_unique<Lanczos>(p.tau), dw = 4;
    } else if (OIIO::Strutil::starts_with(n, "oiio:")) {
        const std::string on = n.substr(5);
        float full = -1;
        for (int i = 0; i < OIIO::Filter2D::num_filters(); ++i) {
            const OIIO::FilterDesc& d = OIIO::Filter2D::get_filterdesc(i);
            if (on == d.name)
                full = d.width;
        }
        if (full < 0) {
            std::vector<std::string> names;
            for (int i = 0; i < OIIO::Filter2D::num_filters(); ++i)
                names.emplace_back(OIIO::Filter2D::get_filterdesc(i).name);
            err = "OIIO has no filter '" + on + "' (it has: " + OIIO::Strutil::join(names, ", ") + ")";
            return nullptr;
        }
        dw = full / 2;
        const double xw = p.xwidth > 0 ? p.xwidth : dw, yw = p.ywidth > 0 ? p.ywidth : dw;
        OIIO::Filter2D* of = OIIO::Filter2D::create(on, float(2 * xw), float(2 * yw));
        if (!of) {
            err = "OIIO cannot make filter '" + on + "'";
            return nullptr;
        }
        f = std::make_unique<FromOIIO>(of);
    } else {
        err = "unknown filter '" + n + "' (box, triangle, gaussian, mitchell, sinc, lanczos, oiio:NAME)";
        return nullptr;
    }
    f->m_name = n;
    f->m_xw = p.xwidth > 0 ? p.xwidth : dw;
    f->m_yw = p.ywidth > 0 ? p.ywidth : dw;
    if (!(f->m_xw > 0 && f->m_yw > 0 && f->m_xw <= 64 && f->m_yw <= 64)) {
        err = "filter width must be in (0, 64]";
        return nullptr;
    }
    return f;
}

}  // namespace hdrfilm
