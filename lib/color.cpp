#include "hdrfilm/color.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/sysutil.h>

#include <cstdlib>

#ifndef HDRFILM_INSTALL_DATADIR
#    define HDRFILM_INSTALL_DATADIR ""
#endif

namespace hdrfilm {

using namespace OIIO;

std::string default_config_path()
{
    if (const char* env = std::getenv("OCIO"); env && *env)
        return env;
    std::string exe = Sysutil::this_program_path();
    std::string bindir = Filesystem::parent_path(exe);
    std::string beside = bindir + "/../share/hdrfilm/ocio/config.ocio";
    if (Filesystem::exists(beside))
        return beside;
    return std::string(HDRFILM_INSTALL_DATADIR) + "/ocio/config.ocio";
}

bool ColorConfig::load(const std::string& path, std::string& err)
{
    if (!Filesystem::exists(path)) {
        err = "colour config not found";
        return false;
    }
    try {
        auto cfg = OCIO::Config::CreateFromFile(path.c_str());
        cfg->validate();
        m_config = cfg;
        m_path = path;
        return true;
    } catch (const OCIO::Exception& e) {
        std::string msg = e.what();
        if (auto nl = msg.find('\n'); nl != std::string::npos)
            msg = msg.substr(0, nl);
        err = "invalid colour config: " + msg;
        return false;
    }
}

std::string ColorConfig::find(const std::string& name) const
{
    if (!m_config || name.empty())
        return "";
    auto cs = m_config->getColorSpace(name.c_str());
    return cs ? cs->getName() : "";
}

OCIO::ConstCPUProcessorRcPtr
ColorConfig::processor(const std::string& src, const std::string& dst,
                       std::string& err, OCIO::OptimizationFlags opt) const
{
    for (const std::string& n : {src, dst})
        if (find(n).empty()) {
            err = "unknown colour space '" + n + "' (not in " + m_path + ")";
            return nullptr;
        }
    try {
        auto p = m_config->getProcessor(src.c_str(), dst.c_str());
        return p->getOptimizedCPUProcessor(OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32, opt);
    } catch (const OCIO::Exception& e) {
        err = std::string("cannot convert ") + src + " to " + dst + ": " + e.what();
        return nullptr;
    }
}

bool ColorConfig::luminance_weights(const std::string& cs, float w[3],
                                    std::string& err) const
{
    std::string xyz = find("cie_xyz_d65_interchange");
    if (xyz.empty())
        xyz = find("CIE-XYZ-D65");
    if (xyz.empty()) {
        err = "the colour config has no CIE-XYZ-D65 space (role cie_xyz_d65_interchange)";
        return false;
    }
    auto p = processor(cs, xyz, err, OCIO::OPTIMIZATION_LOSSLESS);
    if (!p)
        return false;
    for (int i = 0; i < 3; ++i) {
        float rgb[3] = {0, 0, 0};
        rgb[i] = 1.0f;
        p->applyRGB(rgb);
        w[i] = rgb[1];
    }
    return true;
}

void apply_processor_rows(const OCIO::ConstCPUProcessorRcPtr& proc, float* rows,
                          int width, int nrows, int nch, int row_pixels)
{
    const ptrdiff_t xs = ptrdiff_t(nch) * sizeof(float);
    OCIO::PackedImageDesc desc(rows, width, nrows, 3, OCIO::BIT_DEPTH_F32,
                               sizeof(float), xs, xs * (row_pixels ? row_pixels : width));
    proc->apply(desc);
}

void apply_processor(ImageBuf& img, const OCIO::ConstCPUProcessorRcPtr& proc,
                     int nthreads)
{
    if (!proc || proc->isNoOp())
        return;
    const ROI all = img.roi();
    ImageBufAlgo::parallel_image(all, nthreads, [&](ROI r) {
        float* p = static_cast<float*>(img.pixeladdr(r.xbegin, r.ybegin, r.zbegin));
        apply_processor_rows(proc, p, r.width(), r.height(), img.nchannels(), all.width());
    });
}

}  // namespace hdrfilm
