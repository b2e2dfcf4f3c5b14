#include "hdrfilm/color.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/sysutil.h>
#include <OpenImageIO/timer.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <set>

#ifndef HDRFILM_INSTALL_DATADIR
#    define HDRFILM_INSTALL_DATADIR ""
#endif

namespace hdrfilm {

using namespace OIIO;

namespace {

constexpr const char* kBuiltinPrefix = "ocio://";
// OCIO 2.2's ocio://default is the CG config.
constexpr const char* kCgConfig = "cg-config-v1.0.0_aces-v1.3_ocio-v2.1";
constexpr const char* kStudioConfig = "studio-config-v1.0.0_aces-v1.3_ocio-v2.1";

}  // namespace

std::string data_dir()
{
    std::string exe = Sysutil::this_program_path();
    std::string beside = Filesystem::parent_path(exe) + "/../share/hdrfilm";
    if (Filesystem::exists(beside + "/ocio/config.ocio"))
        return beside;
    return HDRFILM_INSTALL_DATADIR;
}

std::vector<std::pair<std::string, std::string>> builtin_configs()
{
    const std::string dir = data_dir() + "/ocio/aces/";
    return {{std::string(kBuiltinPrefix) + "default", dir + kCgConfig + ".ocio"},
            {std::string(kBuiltinPrefix) + kCgConfig, dir + kCgConfig + ".ocio"},
            {std::string(kBuiltinPrefix) + kStudioConfig, dir + kStudioConfig + ".ocio"}};
}

bool resolve_config(const std::string& name, std::string& path, std::string& err)
{
    if (!Strutil::istarts_with(name, kBuiltinPrefix)) {
        path = name;
        return true;
    }
    std::vector<std::string> known;
    for (const auto& [builtin, file] : builtin_configs()) {
        if (Strutil::iequals(name, builtin)) {
            path = file;
            return true;
        }
        known.push_back(builtin);
    }
    err = "unknown built-in colour config (known: " + Strutil::join(known, ", ") + ")";
    return false;
}

std::string default_config_path()
{
    if (const char* env = std::getenv("OCIO"); env && *env)
        return env;
    return data_dir() + "/ocio/config.ocio";
}

void route_ocio_log(const std::string& tool, bool verbose)
{
    // The logging function outlives the caller: OCIO keeps it until exit.
    static std::mutex mutex;
    static std::set<std::string> seen;
    static std::string name;
    name = tool;
    if (!verbose) {
        OCIO::SetLoggingFunction([](const char*) {});
        return;
    }
    OCIO::SetLoggingFunction([](const char* message) {
        std::string line = Strutil::strip(message);
        for (const char* prefix : {"[OpenColorIO Warning]:", "[OpenColorIO Info]:",
                                   "[OpenColorIO Debug]:", "[OpenColorIO Error]:"})
            if (Strutil::starts_with(line, prefix))
                line = Strutil::strip(line.substr(strlen(prefix)));
        std::lock_guard<std::mutex> lock(mutex);
        if (!line.empty() && seen.insert(line).second)
            std::fprintf(stderr, "%s: OCIO: %s\n", name.c_str(), line.c_str());
    });
}

bool ColorConfig::load(const std::string& name, std::string& err)
{
    std::string path;
    if (!resolve_config(name, path, err))
        return false;
    if (!Filesystem::exists(path)) {
        err = "colour config not found";
        if (path != name)  // a built-in whose copy is missing
            err += " (" + path + ", the copy of " + name + ")";
        return false;
    }
    Timer timer;
    try {
        auto cfg = OCIO::Config::CreateFromFile(path.c_str());
        cfg->validate();
        m_config = cfg;
        m_path = path;
        m_load_ms = 1000.0 * timer();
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
    return cs ? cs->getName() : add_power_law(name);
}

std::string ColorConfig::add_power_law(const std::string& name) const
{
    // "Gamma2.2", "Gamma1.8", "Gamma2": OIIO's spelling (its PNG reader
    // writes 1 / gAMA rounded to 0.01 after "Gamma").
    if (!Strutil::istarts_with(name, "Gamma") || name.size() < 6)
        return "";
    const std::string num = name.substr(5);
    char* end = nullptr;
    const double g = std::strtod(num.c_str(), &end);
    if (*end || !std::isdigit(static_cast<unsigned char>(num[0])) || !(g >= 0.1 && g <= 10))
        return "";
    auto lin = m_config->getColorSpace("lin_rec709");
    if (!lin)
        return "";
    try {
        // Linear Rec.709's own way to the reference, after the power law.
        OCIO::TransformRcPtr to_ref;
        if (auto t = lin->getTransform(OCIO::COLORSPACE_DIR_TO_REFERENCE)) {
            to_ref = t->createEditableCopy();
        } else if (auto f = lin->getTransform(OCIO::COLORSPACE_DIR_FROM_REFERENCE)) {
            to_ref = f->createEditableCopy();
            to_ref->setDirection(OCIO::GetInverseTransformDirection(to_ref->getDirection()));
        }
        auto power = OCIO::ExponentTransform::Create();
        const double v[4] = {g, g, g, 1};
        power->setValue(v);
        power->setNegativeStyle(OCIO::NEGATIVE_MIRROR);
        auto group = OCIO::GroupTransform::Create();
        group->appendTransform(power);
        if (to_ref)
            group->appendTransform(to_ref);
        auto cs = OCIO::ColorSpace::Create(lin->getReferenceSpaceType());
        cs->setName(("Gamma" + num).c_str());
        cs->setFamily("Utility");
        cs->setEncoding("sdr-video");
        cs->setDescription(("Rec.709 primaries, a pure power law: linear = value^" + num
                            + " (OIIO's name; added by hdrfilm)").c_str());
        cs->setTransform(group, OCIO::COLORSPACE_DIR_TO_REFERENCE);
        auto edited = m_config->createEditableCopy();
        edited->addColorSpace(cs);
        m_config = edited;
        return cs->getName();
    } catch (const OCIO::Exception&) {
        return "";
    }
}

std::string ColorConfig::xyz(std::string& err) const
{
    // OCIO 2.1's getColorSpace resolves roles, names and aliases alike; the
    // role is asked for by hasRole first so that a space merely named like
    // a role does not stand in for it.
    if (m_config && m_config->hasRole("cie_xyz_d65_interchange"))
        return find("cie_xyz_d65_interchange");
    if (std::string cs = find("CIE-XYZ-D65"); !cs.empty())
        return cs;
    if (m_config && m_config->hasRole("XYZ"))
        return find("XYZ");
    err = "the colour config " + m_path + " has no CIE XYZ D65 space (no role "
          "cie_xyz_d65_interchange, no colour space CIE-XYZ-D65, no role XYZ)";
    return "";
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
    const std::string xyz_cs = xyz(err);
    if (xyz_cs.empty())
        return false;
    auto p = processor(cs, xyz_cs, err, OCIO::OPTIMIZATION_LOSSLESS);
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

void ColorConfig::print_info(std::FILE* out) const
{
    const auto& c = *m_config;
    std::fprintf(out, "config: %s\n", m_path.c_str());
    if (*c.getName())
        std::fprintf(out, "name: %s\n", c.getName());
    std::fprintf(out, "profile: %u.%u\n", c.getMajorVersion(), c.getMinorVersion());

    // Roles, by the colour space they name.
    std::vector<std::pair<std::string, std::string>> roles;
    for (int i = 0; i < c.getNumRoles(); ++i)
        roles.emplace_back(find(c.getRoleName(i)), c.getRoleName(i));
    const std::string inactive = c.getInactiveColorSpaces();
    std::vector<std::string> inactive_names;
    for (auto s : Strutil::splitsv(inactive, ","))
        inactive_names.emplace_back(Strutil::strip(s));

    std::fprintf(out, "colour spaces:\n");
    const int n = c.getNumColorSpaces(OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL);
    for (int i = 0; i < n; ++i) {
        const char* name = c.getColorSpaceNameByIndex(OCIO::SEARCH_REFERENCE_SPACE_ALL,
                                                      OCIO::COLORSPACE_ALL, i);
        auto cs = c.getColorSpace(name);
        std::string line = std::string("  ") + name;
        std::vector<std::string> aliases, its_roles;
        for (size_t a = 0; cs && a < cs->getNumAliases(); ++a)
            aliases.emplace_back(cs->getAlias(a));
        for (const auto& [space, role] : roles)
            if (space == name)
                its_roles.push_back(role);
        if (!aliases.empty())
            line += "  (aliases: " + Strutil::join(aliases, ", ") + ")";
        if (!its_roles.empty())
            line += "  [roles: " + Strutil::join(its_roles, ", ") + "]";
        if (cs && cs->getReferenceSpaceType() == OCIO::REFERENCE_SPACE_DISPLAY)
            line += "  {display-referred}";
        if (std::find(inactive_names.begin(), inactive_names.end(), name) != inactive_names.end())
            line += "  {inactive}";
        std::fprintf(out, "%s\n", line.c_str());
    }
    std::fprintf(out, "displays (default %s):\n", c.getDefaultDisplay());
    for (int d = 0; d < c.getNumDisplays(); ++d) {
        const char* display = c.getDisplay(d);
        std::fprintf(out, "  %s\n", display);
        for (int v = 0; v < c.getNumViews(display); ++v) {
            const char* view = c.getView(display, v);
            const char* vt = c.getDisplayViewTransformName(display, view);
            const char* cs = c.getDisplayViewColorSpaceName(display, view);
            std::string line = std::string("    ") + view + "  (";
            if (vt && *vt)
                line += std::string("view transform ") + vt + ", ";
            std::string space = cs ? cs : "";
            if (space == OCIO::OCIO_VIEW_USE_DISPLAY_NAME)
                space = display;
            line += "colour space " + space + ")";
            std::fprintf(out, "%s\n", line.c_str());
        }
    }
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
