// Image I/O through files and pipes.  See imageio.h.
#include "hdrfilm/imageio.h"
#include "hdrfilm/framestream.h"
#include "hdrfilm/inputcheck.h"
#include "hdrfilm/memory.h"
#include "hdrfilm/parallel.h"
#include "exr_pipe.h"
#include "exr_decode.h"
#include "png_encode.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/fmath.h>
#include <OpenImageIO/imagebufalgo_util.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/parallel.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <functional>
#include <fcntl.h>
#include <limits>
#include <memory>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

namespace hdrfilm {

using namespace OIIO;

namespace {

// Paths of the temporary files being written (a tool's frame writer and its
// main thread may each have one), so that a signal handler can remove them
// (see remove_pending_temporary()).  A slot is claimed by its flag.
constexpr int kPendingSlots = 4;
char g_pending_temp[kPendingSlots][4096] = {};
std::atomic<bool> g_pending_used[kPendingSlots] = {};

struct FormatInfo {
    const char* name;  // our name, as in --format
    const char* ext;   // an extension OIIO maps to its plugin
};

const FormatInfo kFormats[] = {
    {"exr", "exr"}, {"pfm", "pfm"},   {"hdr", "hdr"}, {"tiff", "tif"},
    {"png", "png"}, {"jpeg", "jpg"},  {"pnm", "ppm"}, {"dpx", "dpx"},
};

const char* extension_for(const std::string& format)
{
    for (const auto& f : kFormats)
        if (format == f.name)
            return f.ext;
    return nullptr;
}

// The first line of an OIIO error message, without a leading "file: ".
std::string tidy_error(std::string msg, const std::string& fallback)
{
    msg = Strutil::strip(msg);
    if (auto nl = msg.find('\n'); nl != std::string::npos)
        msg = Strutil::strip(msg.substr(0, nl));
    return msg.empty() ? fallback : msg;
}

// Standard input, held as a list of blocks: a pipe's size is unknown, and
// one growing vector would briefly hold up to 3x the data when it moves.
class BlockReader final : public Filesystem::IOProxy {
public:
    BlockReader() : IOProxy("", Read) {}
    const char* proxytype() const override { return "hdrfilm-blocks"; }
    size_t size() const override { return m_size; }
    bool seek(int64_t offset) override
    {
        m_pos = offset;
        return true;
    }
    size_t read(void* buf, size_t size) override
    {
        size_t n = pread(buf, size, m_pos);
        m_pos += int64_t(n);
        return n;
    }
    size_t pread(void* buf, size_t size, int64_t offset) override
    {
        if (offset < 0 || size_t(offset) >= m_size)
            return 0;
        size = std::min(size, m_size - size_t(offset));
        size_t done = 0;
        while (done < size) {
            size_t at = size_t(offset) + done;
            const Block& block = m_blocks[at / kBlock];
            size_t in_block = at % kBlock;
            size_t n = std::min(size - done, block.used - in_block);
            memcpy(static_cast<char*>(buf) + done, block.data.get() + in_block, n);
            done += n;
        }
        return done;
    }
    // Appends bytes already read.
    void append(const unsigned char* data, size_t size)
    {
        while (size > 0) {
            if (m_blocks.empty() || m_blocks.back().used == kBlock)
                m_blocks.push_back({std::unique_ptr<unsigned char[]>(new unsigned char[kBlock]), 0});
            Block& b = m_blocks.back();
            const size_t n = std::min(size, kBlock - b.used);
            memcpy(b.data.get() + b.used, data, n);
            b.used += n, m_size += n, data += n, size -= n;
        }
    }
    // Reads all of file descriptor `fd`.
    bool fill(int fd, std::string& err)
    {
        for (;;) {
            if (m_blocks.empty() || m_blocks.back().used == kBlock)
                m_blocks.push_back({std::unique_ptr<unsigned char[]>(new unsigned char[kBlock]), 0});
            Block& b = m_blocks.back();
            ssize_t n = ::read(fd, b.data.get() + b.used, kBlock - b.used);
            if (n > 0) {
                b.used += size_t(n);
                m_size += size_t(n);
            } else if (n == 0) {
                return true;
            } else if (errno != EINTR) {
                err = std::string("cannot read standard input: ") + strerror(errno);
                return false;
            }
        }
    }
    const unsigned char* head() const { return m_blocks.empty() ? nullptr : m_blocks[0].data.get(); }
    size_t head_size() const { return m_blocks.empty() ? 0 : m_blocks[0].used; }

private:
    static constexpr size_t kBlock = size_t(1) << 20;
    struct Block {
        std::unique_ptr<unsigned char[]> data;
        size_t used;
    };
    std::vector<Block> m_blocks;
    size_t m_size = 0;
};

}  // namespace

bool frame_allowed(int64_t width, int64_t height, int nchannels, const ReadOptions& opt,
                   std::string& err)
{
    const double pixels = double(width) * double(height);
    if (pixels > double(opt.max_pixels)) {
        err = Strutil::fmt::format("image is {}x{} ({:.4g} pixels), more than --max-pixels {}",
                                   width, height, pixels, opt.max_pixels);
        return false;
    }
    // --max-memory (memory.h): the frame as float, times the copies the
    // tool's work holds, must fit.
    const double copies = std::max(1.0, opt.frame_copies);
    return memory_allows(pixels * nchannels * 4.0 * copies,
                         Strutil::fmt::format("{}a {}x{} frame of {} channels as float",
                                              copies > 1 ? Strutil::fmt::format("{:g} copies of ", copies)
                                                         : std::string(),
                                              width, height, nchannels),
                         err);
}

namespace {

// Checks that need only the header; done before any pixel is allocated.
bool check_spec(const ImageSpec& spec, const ReadOptions& opt, std::string& err)
{
    if (spec.deep) {
        err = "deep images are not supported";
        return false;
    }
    if (spec.width < 1 || spec.height < 1 || spec.depth < 1 || spec.nchannels < 1) {
        err = Strutil::fmt::format("invalid image size {}x{} with {} channels",
                                   spec.width, spec.height, spec.nchannels);
        return false;
    }
    return frame_allowed(spec.width, int64_t(spec.height) * spec.depth, spec.nchannels, opt, err);
}

// Whether the opened file is an OpenEXR whose pixels exr::decode_scanlines
// may decode (it says for certain): ZIP or ZIPS, or also uncompressed if
// `plain` (the frames of a stream, which are in memory anyway).
bool decodable_exr(const ImageInput& in, const std::string& fmt, bool plain)
{
    if (fmt != "openexr" || in.spec().tile_width > 0)
        return false;
    const std::string comp = in.spec().get_string_attribute("compression");
    return comp == "zip" || comp == "zips" || (plain && comp == "none");
}

// Reads the first subimage of an opened ImageInput as float pixels.
// `file_bytes`, when given, is the whole file (`file_size` bytes): ZIP-compressed
// and uncompressed OpenEXR is then decoded by exr::decode_scanlines where it
// can.
bool read_opened(ImageInput& in, const std::string& fmt, ImageBuf& dst,
                 std::string& err, const ReadOptions& opt,
                 const unsigned char* file_bytes = nullptr, size_t file_size = 0)
{
    ImageSpec spec = in.spec();
    if (!check_spec(spec, opt, err))
        return false;
    const std::string cs_tag = spec.get_string_attribute(kColorSpaceAttr);
    spec.set_format(TypeFloat);
    spec.channelformats.clear();
    // What the next writer decides afresh, not metadata of the picture.  A
    // texture's MIP or RIP levels are not read (only the first level is), so
    // what would make OIIO's writer announce them goes too: "textureformat"
    // asks it for MIP levels it would never be given.
    for (const char* a : {"compression", "oiio:subimages", "oiio:BitsPerSample",
                          "openexr:dwaCompressionLevel", "textureformat", "openexr:levelmode",
                          "openexr:roundingmode", kColorSpaceAttr})
        spec.erase_attribute(a);
    std::string cs = cs_tag.empty() ? std::string(spec.get_string_attribute("oiio:ColorSpace"))
                                    : cs_tag;
    // OIIO's readers guess a tag for files that carry none: "Linear" for
    // EXR, "linear" for HDR, "Rec709" (a transfer curve) for PFM.  The float
    // formats are linear; only hdrfilm's own tag says which primaries.
    const bool float_format = fmt == "openexr" || fmt == "hdr" || fmt == "pfm";
    if (cs.empty() || Strutil::iequals(cs, "linear") || (float_format && cs_tag.empty()))
        cs = kDefaultColorSpace;
    spec.attribute("oiio:ColorSpace", cs);

    // Every pixel is read below: OIIO's default zero fill would touch the
    // whole frame once more before the read does.
    dst.reset(spec, InitializePixels::No);
    bool ok = true;
    const ImageSpec& file = in.spec();
    const stride_t ystride = stride_t(spec.width) * spec.nchannels * sizeof(float);
    char* const pixels = static_cast<char*>(dst.localpixels());
    // One data type for every channel: OIIO's read_scanlines() converts
    // through a scratch buffer of up to 64 MB that it allocates afresh on
    // every call (OIIO 2.4 ImageInput::read_scanlines), so a frame paid for
    // its pages twice.  Float files (the stream between tools) are read
    // natively, straight into the frame; other uniform types in bands
    // through one scratch buffer here, converted by OIIO's convert_image.
    const bool uniform = std::all_of(file.channelformats.begin(), file.channelformats.end(),
                                     [&](TypeDesc t) { return t == file.format; });
    if (file_bytes && decodable_exr(in, fmt, true)
        && exr::decode_scanlines(file_bytes, file_size, file, reinterpret_cast<float*>(pixels), 0)) {
        // decoded (exr_decode.h); else OIIO reads it below
    } else if (spec.tile_width > 0 || spec.depth > 1) {
        ok = in.read_image(0, 0, 0, spec.nchannels, TypeFloat, pixels);
    } else if (uniform && file.format == TypeFloat) {
        ok = in.read_native_scanlines(0, 0, spec.y, spec.y + spec.height, 0, pixels);
    } else if (uniform) {
        const size_t native_row = size_t(spec.width) * spec.nchannels * file.format.size();
        const int band = std::max(16, int((4 << 20) / std::max<size_t>(native_row, 1)));
        std::unique_ptr<char[]> scratch(new char[native_row * std::min(band, spec.height)]);
        for (int y = spec.y; ok && y < spec.y + spec.height; y += band) {
            const int yend = std::min(y + band, spec.y + spec.height);
            ok = in.read_native_scanlines(0, 0, y, yend, 0, scratch.get())
                 && convert_image(spec.nchannels, spec.width, yend - y, 1, scratch.get(),
                                  file.format, AutoStride, AutoStride, AutoStride,
                                  pixels + (y - spec.y) * ystride, TypeFloat, AutoStride,
                                  AutoStride, AutoStride);
        }
    } else {
        // Mixed channel types: OIIO converts, in one call (one scratch).
        ok = in.read_scanlines(0, 0, spec.y, spec.y + spec.height, 0, 0, spec.nchannels,
                               TypeFloat, pixels);
    }
    if (!ok) {
        err = tidy_error(in.geterror(), "cannot read the pixels");
        dst.clear();
        return false;
    }
    return true;
}

// Opens `name` (through `proxy` if given) with the plugin for `fmt`.
//
// OpenEXR's core library (OIIO's "openexr:core") reads uncompressed EXR, the
// stream between tools, 2-3x faster with identical pixels, but OIIO 2.4.7's
// core path fails on DWAB files ("Some scanline chunks were missing or
// corrupted").  So the header is read first, and the core path is used only
// for the compressions tests/test_imageio.cpp checks give identical pixels.
std::unique_ptr<ImageInput> open_input(const std::string& fmt, const std::string& name,
                                       Filesystem::IOProxy* proxy, std::string& err)
{
    auto open = [&](bool core) -> std::unique_ptr<ImageInput> {
        OIIO::attribute("openexr:core", int(core));
        ImageSpec config;
        if (proxy) {
            proxy->seek(0);
            config.attribute("oiio:ioproxy", TypeDesc::PTR, &proxy);
        }
        auto in = ImageInput::create(extension_for(fmt == "openexr" ? "exr" : fmt), false,
                                     &config, proxy);
        if (!in || (proxy && !in->supports("ioproxy"))) {
            err = "cannot decode " + fmt + " data" + (proxy ? " from a pipe" : "");
            return nullptr;
        }
        ImageSpec spec;
        if (!in->open(name, spec, config)) {
            err = tidy_error(in->geterror(), "cannot open as " + fmt);
            OIIO::attribute("openexr:core", 0);
            return nullptr;
        }
        OIIO::attribute("openexr:core", 0);
        return in;
    };
    auto in = open(false);
    if (in && fmt == "openexr") {
        std::string comp = in->spec().get_string_attribute("compression", "none");
        if (comp == "none" || comp == "rle" || comp == "zip" || comp == "zips") {
            in->close();
            in = open(true);
        }
    }
    return in;
}

}  // namespace

void remove_pending_temporary() noexcept
{
    for (int i = 0; i < kPendingSlots; ++i)
        if (g_pending_used[i].load() && g_pending_temp[i][0])
            ::unlink(g_pending_temp[i]);
}

int hold_pending(const std::string& path)
{
    if (path.size() >= sizeof(g_pending_temp[0]))
        return -1;
    for (int i = 0; i < kPendingSlots; ++i) {
        bool expected = false;
        if (g_pending_used[i].compare_exchange_strong(expected, true)) {
            g_pending_temp[i][0] = '\0';
            strncpy(g_pending_temp[i], path.c_str(), sizeof(g_pending_temp[i]) - 1);
            return i;
        }
    }
    return -1;
}

void release_pending(int slot)
{
    if (slot < 0 || slot >= kPendingSlots)
        return;
    g_pending_temp[slot][0] = '\0';
    g_pending_used[slot].store(false);
}

std::string output_target(const std::string& path)
{
    std::string p = path;
    for (int hop = 0; hop < 40; ++hop) {  // (the kernel's own limit on links followed)
        struct stat st;
        if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode))
            return p;
        char buf[4096];
        const ssize_t n = ::readlink(p.c_str(), buf, sizeof buf - 1);
        if (n <= 0)
            return p;
        const std::string link(buf, size_t(n));
        const std::string dir = Filesystem::parent_path(p);
        p = link[0] == '/' || dir.empty() ? link : dir + "/" + link;
    }
    return p;
}

std::string detect_format(const unsigned char* b, size_t n)
{
    auto starts = [&](const char* magic, size_t len) {
        return n >= len && memcmp(b, magic, len) == 0;
    };
    auto space = [](unsigned char c) {
        return c == ' ' || c == '\n' || c == '\r' || c == '\t';
    };
    if (starts("\x76\x2f\x31\x01", 4))
        return "openexr";
    if (starts("#?", 2))  // #?RADIANCE, #?RGBE
        return "hdr";
    if (n >= 3 && b[0] == 'P' && (b[1] == 'F' || b[1] == 'f') && space(b[2]))
        return "pfm";
    if (starts("II*\0", 4) || starts("MM\0*", 4) || starts("II+\0", 4)
        || starts("MM\0+", 4))
        return "tiff";
    if (starts("\x89PNG\r\n\x1a\n", 8))
        return "png";
    if (starts("\xff\xd8\xff", 3))
        return "jpeg";
    if (n >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6' && space(b[2]))
        return "pnm";
    if (starts("SDPX", 4) || starts("XPDS", 4))
        return "dpx";
    return "";
}

std::string format_from_extension(const std::string& path)
{
    std::string ext = Strutil::lower(Filesystem::extension(path, false));
    if (ext == "exr" || ext == "sxr" || ext == "mxr")
        return "exr";
    if (ext == "hdr" || ext == "rgbe" || ext == "pic")
        return "hdr";
    if (ext == "tif" || ext == "tiff")
        return "tiff";
    if (ext == "jpg" || ext == "jpeg")
        return "jpeg";
    if (ext == "ppm" || ext == "pgm" || ext == "pnm")
        return "pnm";
    if (ext == "pfm" || ext == "png" || ext == "dpx")
        return ext;
    return "";
}

std::string output_format(const std::string& path, std::string& err)
{
    std::string fmt = format_from_extension(path);
    if (fmt.empty())
        err = "cannot tell the output format from the name (use .exr, .pfm, .hdr, .tif, .png, "
              ".jpg, .ppm or .dpx)";
    return fmt;
}

// ---------------------------------------------------------------- options

// Chosen from bench/formats' table (docs/formats.md), 2048x1024 frames,
// 2 threads: on float data OpenEXR's lossless compressions save 0-22 % for
// 2.7-29x the uncompressed write (rle 0 %, zip 8 %, piz 22 %), so float files
// are written as they are; on half data piz saves 55 % for 2.3x.  TIFF: zip
// saves a third of a 16-bit frame for 21x the write.
const char* const kDefaultExrCompression = "none";
const char* const kDefaultExrHalfCompression = "piz";
const char* const kDefaultTiffCompression = "none";

namespace {

struct DataTypeName {
    const char* name;
    TypeDesc type;
    int bits;
};
const DataTypeName kDataTypes[] = {
    {"half", TypeHalf, 0},     {"float", TypeFloat, 0},    {"uint8", TypeUInt8, 0},
    {"uint16", TypeUInt16, 0}, {"uint10", TypeUInt16, 10}, {"uint12", TypeUInt16, 12},
};

// What each format takes: its data types, its compressions (with the
// range of their levels; lo > hi: no level), and whether --quality applies.
struct CompressionRule {
    const char* name;
    int lo, hi;
};
struct FormatRule {
    const char* format;
    const char* label;
    std::vector<const char*> types;
    std::vector<CompressionRule> compressions;
    bool quality;
};
const std::vector<FormatRule>& format_rules()
{
    // OpenEXR's zip level is zlib's (1-9); DWA's is its quantisation level
    // (OpenEXR's default 45); PNG's zip level is zlib's (0 = stored).
    static const std::vector<FormatRule> rules = {
        {"exr", "OpenEXR", {"half", "float"},
         {{"none", 1, 0}, {"rle", 1, 0}, {"zip", 1, 9}, {"zips", 1, 9}, {"piz", 1, 0},
          {"pxr24", 1, 0}, {"b44", 1, 0}, {"b44a", 1, 0}, {"dwaa", 1, 100000}, {"dwab", 1, 100000}},
         false},
        // PNG's rle and huffman are zlib's strategies Z_RLE and
        // Z_HUFFMAN_ONLY, by OIIO's names for them; auto, one of the two
        // for each piece of rows (png_encode.cpp).
        {"png", "PNG", {"uint8", "uint16"},
         {{"none", 1, 0}, {"zip", 0, 9}, {"auto", 1, 0}, {"rle", 1, 0}, {"huffman", 1, 0}}, false},
        // OIIO 2.4's TIFF writer stores half as float: not offered.
        {"tiff", "TIFF", {"uint8", "uint16", "uint10", "uint12", "float"},
         {{"none", 1, 0}, {"lzw", 1, 0}, {"zip", 1, 9}}, false},
        {"dpx", "DPX", {"uint8", "uint10", "uint12", "uint16", "float"}, {{"none", 1, 0}}, false},
        {"jpeg", "JPEG", {"uint8"}, {}, true},
        // OIIO 2.4.7's PNM writer garbles 16-bit samples (it reads its
        // converted row with the float row's stride): 8 bits only.
        {"pnm", "PNM", {"uint8"}, {}, false},
        {"pfm", "PFM", {"float"}, {}, false},
        {"hdr", "Radiance HDR", {"float"}, {}, false},
    };
    return rules;
}

// "zip:6" -> {"zip", 6}; {"zip", -1} without a level, level -2 if it is not
// a whole number.
std::pair<std::string, int> split_compression(const std::string& text)
{
    auto colon = text.find(':');
    if (colon == std::string::npos)
        return {text, -1};
    const std::string name = text.substr(0, colon), level = text.substr(colon + 1);
    if (level.empty() || level.size() > 6 || !std::all_of(level.begin(), level.end(), ::isdigit))
        return {name, -2};
    return {name, std::stoi(level)};
}

std::string or_list(const std::vector<std::string>& names)
{
    std::string s;
    for (size_t i = 0; i < names.size(); ++i)
        s += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
    return s;
}

}  // namespace

bool parse_data_type(const std::string& name, TypeDesc& type, int& bits)
{
    for (const auto& d : kDataTypes)
        if (name == d.name) {
            type = d.type;
            bits = d.bits;
            return true;
        }
    return false;
}

std::string data_type_name(TypeDesc type, int bits)
{
    if (type == TypeUnknown)
        return "float";
    for (const auto& d : kDataTypes)
        if (type == d.type && (bits == d.bits || (bits == int(8 * type.size()) && d.bits == 0)))
            return d.name;
    return type.c_str();
}

std::string data_type_list()
{
    std::vector<std::string> names;
    for (const auto& d : kDataTypes)
        names.emplace_back(d.name);
    return or_list(names);
}

std::string default_compression(const std::string& format, bool to_stream, TypeDesc dtype)
{
    if (format == "exr")
        return to_stream ? "none" : dtype == TypeHalf ? kDefaultExrHalfCompression : kDefaultExrCompression;
    if (format == "tiff")
        return kDefaultTiffCompression;
    if (format == "png")
        // zlib's Z_RLE strategy after the "sub" filter (docs/formats.md):
        // on the shared HDRIs' frames, dithered or not, files smaller than
        // level 3's in level 1's time.  (hdrdither's dithered codes take
        // "auto", which on smooth undithered frames wrote 1 % more.)
        return "rle";
    return "";
}

bool check_write_options(const std::string& format, const WriteOptions& opt, std::string& err)
{
    const auto& rules = format_rules();
    auto rule = std::find_if(rules.begin(), rules.end(),
                             [&](const FormatRule& r) { return format == r.format; });
    if (rule == rules.end())
        return true;  // an unknown format is write_image()'s to report
    if (opt.dtype != TypeUnknown) {
        const std::string t = data_type_name(opt.dtype, opt.bits);
        if (std::find(rule->types.begin(), rule->types.end(), t) == rule->types.end()) {
            std::vector<std::string> names(rule->types.begin(), rule->types.end());
            err = Strutil::fmt::format("-d {}: {} holds {}", t, rule->label, or_list(names));
            return false;
        }
    }
    if (!opt.compression.empty()) {
        // (Named variables rather than a structured binding, which a
        // lambda below cannot capture in C++17.)
        const auto split = split_compression(opt.compression);
        std::string name = split.first;
        int level = split.second;
        // PNG: the zlib level alone ("--compression 1") is zip at that level.
        if (format == "png" && level == -1 && !name.empty() && name.size() < 3
            && std::all_of(name.begin(), name.end(), ::isdigit))
            level = std::stoi(name), name = "zip";
        std::vector<std::string> names;
        for (const auto& c : rule->compressions)
            names.push_back(c.lo <= c.hi ? Strutil::fmt::format("{}[:{}-{}]", c.name, c.lo, c.hi)
                                         : std::string(c.name));
        if (rule->compressions.empty()) {
            err = Strutil::fmt::format("--compression: {} has no choice of compression{}",
                                       rule->label, rule->quality ? " (use --quality)" : "");
            return false;
        }
        auto c = std::find_if(rule->compressions.begin(), rule->compressions.end(),
                              [&](const CompressionRule& r) { return name == r.name; });
        if (c == rule->compressions.end() || level == -2 || (level >= 0 && c->lo > c->hi)
            || (level >= 0 && (level < c->lo || level > c->hi))) {
            err = Strutil::fmt::format("--compression: '{}' is not one of {}'s: {}",
                                       opt.compression, rule->label, or_list(names));
            return false;
        }
    }
    if (opt.quality != 0 && !rule->quality) {
        err = Strutil::fmt::format("--quality is for JPEG files (.jpg), not {}", rule->label);
        return false;
    }
    return true;
}

int64_t fit_half_range(ImageBuf& img, Nonfinite policy, int nthreads)
{
    std::atomic<int64_t> total{0};
    const bool change = policy == Nonfinite::Fix || policy == Nonfinite::Black;
    // The tools' images are float and in memory (read_image()).
    if (img.spec().format != TypeFloat || !img.localpixels())
        img.read(0, 0, true, TypeFloat);
    const int nch = img.nchannels();
    ImageBufAlgo::parallel_image(img.roi(), nthreads, [&](ROI roi) {
        int64_t n = 0;
        for (int y = roi.ybegin; y < roi.yend; ++y) {
            float* p = static_cast<float*>(img.pixeladdr(roi.xbegin, y, roi.zbegin));
            for (int i = 0; i < (roi.xend - roi.xbegin) * nch; ++i)
                if (std::abs(p[i]) > kHalfMax && std::isfinite(p[i])) {
                    ++n;
                    if (change)
                        p[i] = policy == Nonfinite::Fix ? std::copysign(kHalfMax, p[i]) : 0.0f;
                }
        }
        total += n;
    });
    return total;
}

namespace {

// `head` is the data's first `head_size` bytes; all of it if `whole`.
bool decode(Filesystem::IOProxy& proxy, const unsigned char* head, size_t head_size,
            ImageBuf& dst, std::string& err, const ReadOptions& opt, bool whole = false)
{
    std::string fmt = detect_format(head, head_size);
    if (fmt.empty()) {
        err = "not an image (unrecognised data: expected OpenEXR, Radiance HDR, "
              "PFM, TIFF, PNG, JPEG, PNM or DPX)";
        return false;
    }
    const std::string fake = std::string("stdin.")
                             + extension_for(fmt == "openexr" ? "exr" : fmt);
    if (!check_extent(fmt, proxy, err))
        return false;
    LibpngStderr quiet(fmt == "png");
    auto in = open_input(fmt, fake, &proxy, err);
    bool ok = in && read_opened(*in, fmt, dst, err, opt, whole ? head : nullptr, head_size);
    if (in)
        in->close();
    // OIIO's messages name the placeholder file; say what it stands for.
    for (size_t at; (at = err.find("\"" + fake + "\"")) != std::string::npos;)
        err.replace(at, fake.size() + 2, "standard input");
    return ok;
}

}  // namespace

bool read_image_from_fd(int fd, const std::string& prefix, ImageBuf& dst, std::string& err,
                        const ReadOptions& opt)
{
    BlockReader blocks;
    blocks.append(reinterpret_cast<const unsigned char*>(prefix.data()), prefix.size());
    if (!blocks.fill(fd, err))
        return false;
    if (blocks.size() == 0) {
        err = "empty input";
        return false;
    }
    return decode(blocks, blocks.head(), blocks.head_size(), dst, err, opt);
}

bool read_image_from_memory(const std::vector<unsigned char>& bytes,
                            ImageBuf& dst, std::string& err,
                            const ReadOptions& opt)
{
    if (bytes.empty()) {
        err = "empty input";
        return false;
    }
    Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
    return decode(proxy, bytes.data(), bytes.size(), dst, err, opt, true);
}

bool check_image_file(const std::string& path, std::string& fmt, std::string& err)
{
    struct stat st;
    if (::stat(path.c_str(), &st) != 0) {
        err = errno == ENOENT ? "no such file" : strerror(errno);
        return false;
    }
    if (S_ISDIR(st.st_mode)) {
        err = "is a folder, not an image";
        return false;
    }
    if (S_ISREG(st.st_mode) && st.st_size == 0) {
        err = "empty file";
        return false;
    }
    // Pick the reader by content, not by name: a PFM called .exr still reads.
    unsigned char head[16] = {0};
    size_t got = 0;
    if (FILE* f = fopen(path.c_str(), "rb")) {
        got = fread(head, 1, sizeof(head), f);
        fclose(f);
    } else {
        err = strerror(errno);
        return false;
    }
    fmt = detect_format(head, got);
    if (fmt.empty()) {
        err = "not an image (unrecognised data: expected OpenEXR, Radiance HDR, "
              "PFM, TIFF, PNG, JPEG, PNM or DPX)";
        return false;
    }
    // check_extent() knows which formats it checks (others pass).
    Filesystem::IOFile file(path, Filesystem::IOProxy::Read);
    return check_extent(fmt, file, err);
}

bool read_image(const std::string& path, ImageBuf& dst, std::string& err,
                const ReadOptions& opt)
{
    if (path == "-") {
        if (isatty(0)) {
            err = "no input: standard input is a terminal "
                  "(give a file name, or pipe an image in)";
            return false;
        }
        if (!read_image_from_fd(0, "", dst, err, opt)) {
            if (err == "empty input")
                err = "empty input (nothing on standard input)";
            return false;
        }
        return true;
    }
    std::string fmt;
    if (!check_image_file(path, fmt, err))
        return false;
    if (fmt == "pfm") {
        // As a stream's frame (framestream.h): its header checked, and a
        // file cut short said to be so, with the bytes it holds.
        const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0) {
            err = strerror(errno);
            return false;
        }
        FrameReader reader(fd, "", opt);
        FrameBytes bytes;
        const int r = reader.next(bytes, err);
        ::close(fd);
        const std::string first = "frame 1 (byte 0): ";
        if (r < 0 && err.compare(0, first.size(), first) == 0)
            err = err.substr(first.size());
        return r > 0 && read_image_from_memory(bytes.bytes, dst, err, opt);
    }
    LibpngStderr quiet(fmt == "png");
    auto in = open_input(fmt, path, nullptr, err);
    if (!in)
        return false;
    const int parts = in->spec().get_int_attribute("oiio:subimages", 1);
    if (parts > 1 && opt.warning)
        *opt.warning = Strutil::fmt::format("{} parts (subimages): only the first is read", parts);
    // ZIP-compressed OpenEXR: the whole file for exr::decode_scanlines (it
    // reads the chunks from memory; a short read leaves it to OIIO).  An
    // uncompressed file is read by OIIO, straight into the frame, instead
    // of being held twice.
    std::vector<unsigned char> bytes;
    struct stat st;
    if (decodable_exr(*in, fmt, false) && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
        if (FILE* f = fopen(path.c_str(), "rb")) {
            bytes.resize(size_t(st.st_size));
            if (fread(bytes.data(), 1, bytes.size(), f) != bytes.size())
                bytes.clear();
            fclose(f);
        }
    }
    bool ok = read_opened(*in, fmt, dst, err, opt, bytes.empty() ? nullptr : bytes.data(),
                          bytes.size());
    in->close();
    return ok;
}

// ---------------------------------------------------------------- writing

namespace {

std::string resolve_format(const std::string& path, const WriteOptions& opt,
                           std::string& err)
{
    if (opt.format.empty())  // a file's name says, "" and `err` if not; the stream is EXR
        return path == "-" ? "exr" : output_format(path, err);
    std::string fmt = opt.format;
    if (fmt == "openexr")
        fmt = "exr";
    if (fmt == "tif")
        fmt = "tiff";
    if (fmt == "jpg")
        fmt = "jpeg";
    if (!extension_for(fmt)) {
        err = "unknown output format '" + opt.format + "'";
        return "";
    }
    return fmt;
}

// The data type a format is written with when none is asked for.
TypeDesc default_type(const std::string& fmt)
{
    return (fmt == "png" || fmt == "jpeg" || fmt == "pnm" || fmt == "dpx") ? TypeUInt8 : TypeFloat;
}

ImageSpec output_spec(const ImageSpec& src, const std::string& fmt,
                      const WriteOptions& opt, bool to_stream)
{
    ImageSpec spec = src;
    spec.set_format(opt.dtype == TypeUnknown ? default_type(fmt) : opt.dtype);
    spec.channelformats.clear();
    if (opt.bits > 0)
        spec.attribute("oiio:BitsPerSample", opt.bits);
    const std::string comp = opt.compression.empty() ? default_compression(fmt, to_stream, spec.format)
                                                     : opt.compression;
    if (fmt == "png") {
        // OIIO's PNG writer takes the zlib level as png:compressionLevel;
        // "compression" names a zlib strategy there, left at its default.
        auto [name, level] = split_compression(comp);
        if (level < 0)
            level = name == "none" ? 0 : name == "zip" ? 6 : 1;  // zlib's default
        if (std::all_of(name.begin(), name.end(), ::isdigit))
            level = std::stoi(name);
        spec.attribute("png:compressionLevel", std::clamp(level, 0, 9));
        if (name == "rle" || name == "huffman" || name == "auto")
            spec.attribute("compression", name);  // OIIO's name of the strategy (auto: ours)
        // libpng's "sub" filter (0x10) alone: at zlib levels 1-3 the fastest
        // choice measured (bench/formats), for files about 10% larger than
        // with libpng's adaptive choice, kept for the higher levels.
        if (level <= 3)
            spec.attribute("png:filter", 0x10);
    }
    if (fmt == "exr" || fmt == "tiff")
        spec.attribute("compression", comp);
    if (fmt == "jpeg" && opt.quality > 0)
        spec.attribute("compression", Strutil::fmt::format("jpeg:{}", opt.quality));
    if (fmt == "exr") {
        std::string cs = spec.get_string_attribute("oiio:ColorSpace");
        if (!cs.empty())
            spec.attribute(kColorSpaceAttr, cs);
    }
    return spec;
}

bool encode_with_oiio(const ImageBuf& img, const std::string& fmt,
                      const WriteOptions& opt, const std::string& filename,
                      Filesystem::IOProxy* proxy, std::string& err)
{
    auto out = ImageOutput::create(extension_for(fmt));
    if (!out) {
        err = "no writer for " + fmt;
        return false;
    }
    ImageSpec spec = output_spec(img.spec(), fmt, opt, proxy != nullptr);
    const TypeDesc t = spec.format;
    const bool native_rows = (t == TypeUInt8 || t == TypeUInt16) && img.spec().format == TypeFloat
                             && img.localpixels() && spec.tile_width == 0;
    // PNG at zlib levels 1-3 (the "sub" filter) is deflated on every thread
    // (lib/png_encode.cpp says why).  OIIO writes the file into memory:
    // without alpha, as a one-row image, whose chunks but the data are
    // kept (png_from_rows); with alpha, which OIIO de-associates, the
    // whole image in stored blocks (png_recompress).
    const int png_level = fmt == "png" && spec.get_int_attribute("png:filter", 0) == 0x10
                              ? spec.get_int_attribute("png:compressionLevel", 0)
                              : 0;
    const bool png_rows = png_level > 0 && native_rows
                          && (spec.alpha_channel < 0 || spec.get_int_attribute("oiio:UnassociatedAlpha", 0));
    const std::string png_strategy = spec.get_string_attribute("compression");
    std::vector<unsigned char> png_bytes;
    Filesystem::IOVecOutput png_mem(png_bytes);
    ImageSpec open_spec = spec;
    if (png_level > 0) {
        open_spec.attribute("png:compressionLevel", 0);
        open_spec.attribute("png:filter", 0x08);  // PNG_FILTER_NONE
        if (png_rows) {
            open_spec.height = 1;
        } else {
            const ImageSpec& s = img.spec();
            png_bytes.reserve(size_t(s.image_pixels()) * s.nchannels * spec.format.size()
                              + size_t(s.height) * 8 + 65536);
        }
        out->set_ioproxy(&png_mem);
    } else if (proxy && !out->set_ioproxy(proxy)) {
        err = "the " + fmt + " writer cannot write to a stream";
        return false;
    }
    if (!out->open(filename, open_spec)) {
        err = tidy_error(out->geterror(), "cannot write " + fmt);
        return false;
    }
    bool ok;
    std::unique_ptr<char[]> native;
    if ((fmt == "dpx" || fmt == "tiff" || png_level > 0) && native_rows) {
        // OIIO 2.4's DPX, TIFF and PNG writers turn float rows into integers
        // one row at a time on the calling thread, more time than the encoding
        // itself (bench/formats).  Here the rows are converted on every
        // thread with the function those writers call (OIIO::convert_type,
        // row by row: the same values), then written in one call.
        const size_t row = size_t(spec.width) * spec.nchannels;
        native.reset(new char[row * t.size() * size_t(spec.height)]);
        // convert_type stores 4 values at a time with 8-byte stores: a row
        // that does not start 8-byte aligned (width x channels not a
        // multiple of 4) is converted into aligned scratch and copied.
        parallel_chunks(0, spec.height, 0, [&](int64_t j0, int64_t j1) {
            std::vector<uint64_t> scratch((row * t.size() + 7) / 8);
            for (int64_t j = j0; j < j1; ++j) {
                const float* src = static_cast<const float*>(img.pixeladdr(spec.x, spec.y + int(j)));
                char* dst = native.get() + size_t(j) * row * t.size();
                void* to = reinterpret_cast<uintptr_t>(dst) % 8 ? static_cast<void*>(scratch.data()) : dst;
                if (t == TypeUInt8)
                    convert_type(src, static_cast<unsigned char*>(to), row);
                else
                    convert_type(src, static_cast<unsigned short*>(to), row);
                if (to != dst)
                    std::memcpy(dst, to, row * t.size());
            }
        });
        ok = out->write_image(t, native.get());
        if (!ok)
            err = tidy_error(out->geterror(), "cannot write " + fmt);
    } else {
        ok = img.write(out.get());
        if (!ok)
            err = tidy_error(img.geterror(), "cannot write " + fmt);
    }
    if (!out->close() && ok) {
        err = tidy_error(out->geterror(), "cannot finish writing " + fmt);
        ok = false;
    }
    if (ok && png_level > 0) {
        ok = png_rows ? png_from_rows(png_bytes, reinterpret_cast<const unsigned char*>(native.get()),
                                      spec.height, png_level, png_strategy, err)
                      : png_recompress(png_bytes, png_level, png_strategy, err);
        if (ok && proxy)
            ok = proxy->write(png_bytes.data(), png_bytes.size()) == png_bytes.size();
        else if (ok) {
            Filesystem::IOFile file(filename, Filesystem::IOProxy::Write);
            ok = file.mode() == Filesystem::IOProxy::Write
                 && file.write(png_bytes.data(), png_bytes.size()) == png_bytes.size();
        }
        if (!ok && err.empty())
            err = std::string("write failed: ") + strerror(errno);
    }
    return ok;
}

}  // namespace

void widen_pipe(int fd)
{
    struct stat st;
    if (fstat(fd, &st) == 0 && S_ISFIFO(st.st_mode))
        (void)fcntl(fd, F_SETPIPE_SZ, 1 << 20);
}

bool write_all(int fd, const unsigned char* data, size_t size, std::string& err)
{
    while (size > 0) {
        ssize_t n = ::write(fd, data, size);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            err = errno == EPIPE ? "broken pipe (the reading end was closed)"
                                 : std::string("write failed: ") + strerror(errno);
            return false;
        }
        data += n;
        size -= size_t(n);
    }
    return true;
}

bool encode_pfm(const ImageBuf& img, std::vector<unsigned char>& bytes,
                std::string& err)
{
    const ImageSpec& spec = img.spec();
    const int nch = spec.nchannels;
    if (nch != 1 && nch < 3) {
        err = "PFM holds 1 or 3 channels, the image has 2";
        return false;
    }
    const int outch = nch == 1 ? 1 : 3;
    const int w = spec.width, h = spec.height;
    std::string header = Strutil::fmt::format("{}\n{} {}\n-1.0\n",
                                              outch == 1 ? "Pf" : "PF", w, h);
    bytes.assign(header.begin(), header.end());
    const size_t rowbytes = size_t(w) * outch * sizeof(float);
    const size_t start = bytes.size();
    bytes.resize(start + rowbytes * size_t(h));
    // PFM stores the bottom row first.
    ROI roi = spec.roi();
    roi.chend = outch;
    for (int j = 0; j < h; ++j) {
        ROI row = roi;
        row.ybegin = spec.y + (h - 1 - j);
        row.yend = row.ybegin + 1;
        float* dst = reinterpret_cast<float*>(bytes.data() + start + rowbytes * j);
        if (!img.get_pixels(row, TypeFloat, dst)) {
            err = "cannot read pixels for PFM";
            return false;
        }
        if (!littleendian())  // negative scale = little-endian data
            swap_endian(dst, w * outch);
    }
    return true;
}

bool encode_image(const ImageBuf& img, const WriteOptions& opt,
                  std::vector<unsigned char>& bytes, std::string& err)
{
    std::string fmt = resolve_format("-", opt, err);
    if (fmt.empty())
        return false;
    if (fmt == "pfm")
        return encode_pfm(img, bytes, err);
    // Reserve what an uncompressed file needs, so the buffer never grows
    // by reallocation (which briefly holds 1.5-3x the frame).
    const ImageSpec& s = img.spec();
    bytes.clear();
    bytes.reserve(size_t(s.image_pixels()) * s.nchannels * sizeof(float)
                  + size_t(s.height) * 16 + 65536);
    Filesystem::IOVecOutput proxy(bytes);
    return encode_with_oiio(img, fmt, opt, std::string("stdout.") + extension_for(fmt),
                            &proxy, err);
}

bool write_to_fd(const ImageBuf& img, int fd, const WriteOptions& opt, std::string& err)
{
    // The stream's own format, uncompressed scanline EXR in increasing
    // y, goes straight into the pipe (lib/exr_pipe.cpp), without a
    // copy of the frame in memory; others are encoded, then written.
    const std::string fmt = resolve_format("-", opt, err);
    if (fmt.empty())
        return false;
    const ImageSpec spec = output_spec(img.spec(), fmt, opt, true);
    const std::string order = spec.get_string_attribute("openexr:lineOrder", "increasingY");
    if (fmt == "exr" && spec.get_string_attribute("compression") == "none"
        && spec.tile_width == 0 && spec.depth <= 1 && order == "increasingY") {
        ExrPipeProxy pipe(fd, spec.y, spec.height,
                          int64_t(spec.width) * spec.nchannels * int64_t(spec.format.size()));
        const bool ok = encode_with_oiio(img, fmt, opt, "stdout.exr", &pipe, err);
        std::string why;
        if (!pipe.finished(why) || !ok) {
            if (!why.empty() && (!pipe.error_text().empty() || ok))
                err = why;
            return false;
        }
        return true;
    }
    std::vector<unsigned char> bytes;
    if (!encode_image(img, opt, bytes, err))
        return false;
    return write_all(fd, bytes.data(), bytes.size(), err);
}

bool write_image(const ImageBuf& img, const std::string& path,
                 const WriteOptions& opt, std::string& err)
{
    if (path == "-") {
        if (isatty(1)) {
            err = "refusing to write image data to a terminal "
                  "(redirect it, pipe it, or give -o FILE)";
            return false;
        }
        return write_to_fd(img, 1, opt, err);
    }

    if (Filesystem::is_directory(path)) {
        err = "is a folder";
        return false;
    }
    std::string fmt = resolve_format(path, opt, err);
    if (fmt.empty())
        return false;
    return write_file_atomic(path, [&](int fd, const std::string& tmp, std::string& e) {
        if (fmt == "pfm") {
            std::vector<unsigned char> bytes;
            return encode_pfm(img, bytes, e) && write_all(fd, bytes.data(), bytes.size(), e);
        }
        // OIIO's writers open the temporary again by name.  Through the
        // descriptor's /proc link they reopen the file mkstemp made, and a
        // late open after a signal handler has removed the name makes no
        // new file (by name, it made an empty temporary again, which the
        // dying process left behind: cli_bad_input, SIGINT while writing).
        char via[64];
        std::snprintf(via, sizeof via, "/proc/self/fd/%d", fd);
        const std::string opened = ::access(via, F_OK) == 0 ? std::string(via) : tmp;
        if (encode_with_oiio(img, fmt, opt, opened, nullptr, e))
            return true;
        // A writer's message names the file it opened ("Failed to write
        // pixel data to image file "/proc/self/fd/3"", a full disk): the
        // user's name instead, the one file the user knows.
        e = Strutil::replace(e, opened, path, true);
        return false;
    }, err);
}

bool check_output_path(const std::string& path, std::string& err)
{
    if (Filesystem::is_directory(path)) {
        err = "is a folder";
        return false;
    }
    std::string dir = Filesystem::parent_path(path);
    if (dir.empty())
        dir = ".";
    if (!Filesystem::is_directory(dir)) {
        err = "cannot write: folder '" + dir + "' does not exist";
        return false;
    }
    if (::access(dir.c_str(), W_OK | X_OK) != 0) {
        err = "cannot write in folder '" + dir + "': " + strerror(errno);
        return false;
    }
    return true;
}

namespace {

// A failed write into `fd`'s file because the disk is full says so: ": No
// space left on device" ends `err`, unless it says so already (write_all's
// "write failed: ...").  OpenEXR's exception text ("Failed to write pixel
// data to image file ...") and OIIO's TIFF and HDR writers' messages drop
// errno, and errno may be another call's by the time the writer gives up:
// so a write that left ENOSPC in `write_errno` is one, and so is one into a
// file system with no block left to the writer (statvfs's f_bavail, or
// f_bfree for root, who may use the reserve).  Only for a `regular` file:
// the file system of a device's or a FIFO's name is not where its data go.
void note_full_disk(int fd, int write_errno, bool regular, std::string& err)
{
    const std::string why = strerror(ENOSPC);
    if (err.find(why) != std::string::npos)
        return;
    struct statvfs vfs;
    if (write_errno != ENOSPC
        && !(regular && fstatvfs(fd, &vfs) == 0
             && (geteuid() == 0 ? vfs.f_bfree : vfs.f_bavail) == 0))
        return;
    while (!err.empty() && (err.back() == '.' || err.back() == ' '))
        err.pop_back();  // "... File output failed." goes on: "failed: No space ..."
    err += (err.empty() ? "" : ": ") + why;
}

}  // namespace

bool write_file_atomic(const std::string& named,
                       const std::function<bool(int, const std::string&, std::string&)>& fill,
                       std::string& err)
{
    // Through symbolic links to the file they name: the link stays a link.
    const std::string path = output_target(named);
    if (!check_output_path(path, err))
        return false;
    struct stat old;
    const bool exists = ::stat(path.c_str(), &old) == 0;
    if (exists && !S_ISREG(old.st_mode)) {
        // A device or a pipe (/dev/null, a FIFO): written straight into, as
        // any program writes it; a file renamed over it would replace it.
        const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
        if (fd < 0) {
            err = strerror(errno);
            return false;
        }
        errno = 0;  // what the writer leaves, if a write of its failed
        bool ok = fill(fd, path, err);
        if (!ok)
            note_full_disk(fd, errno, false, err);
        if (::close(fd) != 0 && ok) {
            err = std::string("write failed: ") + strerror(errno);
            ok = false;
        }
        return ok;
    }
    std::string dir = Filesystem::parent_path(path);
    if (dir.empty())
        dir = ".";
    // A hidden temporary beside the target, renamed over it when complete.
    std::string tmpl = dir + "/." + Filesystem::filename(path) + ".XXXXXX";
    if (tmpl.size() >= sizeof(g_pending_temp[0])) {
        err = "path too long";
        return false;
    }
    // The name is made in the pending slot itself (mkstemp fills in the
    // X's and then creates the file), so that a signal at any moment after
    // the file exists finds it there to remove: named only after mkstemp
    // returned, a SIGINT in between left an empty temporary behind.
    const int slot = hold_pending(tmpl);
    std::vector<char> local(tmpl.begin(), tmpl.end());
    local.push_back('\0');
    // (No free slot: unnamed to the signal handler, as before.)
    char* name = slot >= 0 ? g_pending_temp[slot] : local.data();
    int fd = mkstemp(name);
    if (fd < 0) {
        err = std::string("cannot write in '") + dir + "': " + strerror(errno);
        release_pending(slot);
        return false;
    }
    const std::string tmp(name);
    mode_t mask = umask(0);
    umask(mask);
    fchmod(fd, 0666 & ~mask);  // mkstemp makes 0600; give the usual mode

    errno = 0;  // what the writer leaves, if a write of its failed
    bool ok = fill(fd, tmp, err);
    if (!ok)
        note_full_disk(fd, errno, true, err);  // (the temporary still holds its blocks)
    // The file it replaces keeps its mode (a private 0600 file stays so),
    // and as root its owner; set once written (a read-only mode would stop
    // a writer that opens the temporary again).
    if (ok && exists) {
        fchmod(fd, old.st_mode & 07777);
        if (geteuid() == 0) {
            const int r = fchown(fd, old.st_uid, old.st_gid);  // (failing: the mode alone)
            (void)r;
        }
    }
    if (::close(fd) != 0 && ok) {
        err = std::string("write failed: ") + strerror(errno);
        ok = false;
    }
    if (ok && ::rename(tmp.c_str(), path.c_str()) != 0) {
        err = std::string("cannot rename into place: ") + strerror(errno);
        ok = false;
    }
    if (!ok)
        ::unlink(tmp.c_str());
    release_pending(slot);
    return ok;
}

bool write_file_atomic(const std::string& path, const std::string& bytes, std::string& err)
{
    return write_file_atomic(path, [&](int fd, const std::string&, std::string& e) {
        return write_all(fd, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), e);
    }, err);
}

}  // namespace hdrfilm
