// Colour management through OpenColorIO (docs/color.md).
#pragma once

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/imagebuf.h>

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace hdrfilm {

namespace OCIO = OCIO_NAMESPACE;

/// hdrfilm's data directory: <executable>/../share/hdrfilm (the same place
/// in the build tree and once installed), else the install prefix's.
std::string data_dir();

/// The built-in configs, as OCIO 2.2 and later name them ("ocio://default",
/// "ocio://cg-config-v1.0.0_aces-v1.3_ocio-v2.1", ...), and the shipped
/// copies they map to (ocio/aces/*.ocio): OCIO 2.1 has no built-ins.
std::vector<std::pair<std::string, std::string>> builtin_configs();

/// A --colorconfig or $OCIO value as a file: a path is itself, an ocio://
/// name its shipped copy.  False and a one-line `err` (listing the known
/// names) for an unknown ocio:// name.
bool resolve_config(const std::string& name, std::string& path, std::string& err);

/// The config a tool uses when --colorconfig is not given: $OCIO if set,
/// else hdrfilm's own, data_dir()/ocio/config.ocio.
std::string default_config_path();

/// OCIO's log lines are not printed (OCIO prints warnings about a config
/// on stderr as it reads it, such as the ACES configs' "Inactive ... is
/// neither a color space nor a named transform").  Under `verbose` each
/// distinct line is printed once, as "tool: OCIO: ...".  OCIO's errors are
/// exceptions, which the callers turn into one line.
void route_ocio_log(const std::string& tool, bool verbose);

/// An OCIO config and the questions hdrfilm asks of it.
class ColorConfig {
public:
    /// Loads and validates `name` (a path or an ocio:// name).  False and a
    /// one-line `err` on failure.
    bool load(const std::string& name, std::string& err);

    /// The file read (an ocio:// name resolved).
    const std::string& path() const { return m_path; }
    /// Milliseconds load() took (reading, parsing, validating).
    double load_ms() const { return m_load_ms; }
    OCIO::ConstConfigRcPtr config() const { return m_config; }

    /// The config's own name of a colour space given by name, alias or
    /// role (case-insensitive), or "" if it has none.  OIIO's name of a
    /// pure power law, "GammaG" (its PNG reader's tag from a gAMA chunk,
    /// hdrgamma --gamma's output tag), is a space the config gains the
    /// first time it is asked for, if the config has lin_rec709: in = out^G
    /// of linear Rec.709 (negatives mirrored, as hdrgamma writes them).
    std::string find(const std::string& name) const;

    /// The config's CIE XYZ (D65 white) space: the role
    /// cie_xyz_d65_interchange, else a space named or aliased CIE-XYZ-D65,
    /// else the role XYZ; "" and `err` naming what is missing if none.
    std::string xyz(std::string& err) const;

    /// A float CPU processor from colour space `src` to `dst`.
    OCIO::ConstCPUProcessorRcPtr
    processor(const std::string& src, const std::string& dst, std::string& err,
              OCIO::OptimizationFlags opt = OCIO::OPTIMIZATION_DEFAULT) const;

    /// Relative-luminance weights of colour space `cs`: the Y row of its
    /// RGB -> CIE XYZ (D65) matrix, measured through the config (xyz()).
    bool luminance_weights(const std::string& cs, float w[3], std::string& err) const;

    /// --colorconfig-info: the path and profile, the colour spaces with
    /// their aliases and roles, the displays and their views.
    void print_info(std::FILE* out) const;

private:
    std::string add_power_law(const std::string& name) const;
    // Mutable: find() adds the power-law spaces it is asked for.
    mutable OCIO::ConstConfigRcPtr m_config;
    std::string m_path;
    double m_load_ms = 0;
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
