// Colour management through OpenColorIO.
#pragma once

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/imagebuf.h>

#include <string>

namespace hdrfilm {

namespace OCIO = OCIO_NAMESPACE;

/// The config a tool uses when --colorconfig is not given: $OCIO if set,
/// else hdrfilm's own, at <executable>/../share/hdrfilm/ocio/config.ocio
/// (the same place in the build tree and once installed).
std::string default_config_path();

/// An OCIO config and the questions hdrfilm asks of it.
class ColorConfig {
public:
    /// Loads and validates `path`.  False and a one-line `err` on failure.
    bool load(const std::string& path, std::string& err);

    const std::string& path() const { return m_path; }
    OCIO::ConstConfigRcPtr config() const { return m_config; }

    /// The config's own name of a colour space given by name, alias or
    /// role (case-insensitive), or "" if it has none.
    std::string find(const std::string& name) const;

    /// A float CPU processor from colour space `src` to `dst`.
    OCIO::ConstCPUProcessorRcPtr
    processor(const std::string& src, const std::string& dst, std::string& err,
              OCIO::OptimizationFlags opt = OCIO::OPTIMIZATION_DEFAULT) const;

    /// Relative-luminance weights of colour space `cs`: the Y row of its
    /// RGB -> CIE XYZ (D65) matrix, measured through the config.
    bool luminance_weights(const std::string& cs, float w[3], std::string& err) const;

private:
    OCIO::ConstConfigRcPtr m_config;
    std::string m_path;
};

/// Applies `proc` in place to the first three channels of the float pixels
/// `rows` (width x nrows, nch interleaved channels, nch >= 3; rows are
/// `row_pixels` pixels apart, 0 = width).
void apply_processor_rows(const OCIO::ConstCPUProcessorRcPtr& proc, float* rows,
                          int width, int nrows, int nch, int row_pixels = 0);

/// Applies `proc` in place to the first three channels of float `img`, in
/// parallel over rows.
void apply_processor(OIIO::ImageBuf& img, const OCIO::ConstCPUProcessorRcPtr& proc,
                     int nthreads = 0);

}  // namespace hdrfilm
