#include "hdrfilm/tool.h"
#include "hdrfilm/channels.h"
#include "hdrfilm/options.h"

#include "hdrfilm/memory.h"
#include "hdrfilm/sequence.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/sysutil.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <malloc.h>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <sys/stat.h>

#ifndef HDRFILM_VERSION
#    define HDRFILM_VERSION "0.0.0"
#endif

namespace hdrfilm {

namespace {
constexpr int kPipeBytes = 256 << 10;  // the pipes' size the tools ask for
// --format's names (the message below spells them out in this order).
const std::vector<std::string> kStreamFormats = {"exr", "pfm", "hdr", "tiff",
                                                 "png", "jpeg", "pnm", "dpx"};
}  // namespace

using namespace OIIO;

const char* version() { return HDRFILM_VERSION; }

namespace {

extern "C" void on_fatal_signal(int sig)
{
    remove_pending_temporary();
    std::signal(sig, SIG_DFL);
    std::raise(sig);
}

}  // namespace

Tool::Tool(std::string name, std::string summary, std::string example)
    : m_name(std::move(name)), m_summary(std::move(summary)), m_example(std::move(example))
{
    // A stream's frames come one after another at the same size.  glibc
    // would map each frame-sized buffer afresh and unmap it when freed, so
    // every frame paid its page faults again.  Buffers up to 32 MiB (glibc's
    // largest mmap threshold; a 2048x1024 float RGB frame is 24 MiB) come
    // from the heap instead, and the heap keeps what was freed for the next
    // frame.  Larger frames are still mapped afresh.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    m_ap.prog(m_name)
        .intro(m_name + " -- " + m_summary)
        .usage(m_name + " [options] [INPUT] [-o OUTPUT]")
        .exit_on_error(false)
        .add_help(false);
    m_ap.arg("filename").hidden().action(
        [this](cspan<const char*> a) { m_positional.emplace_back(a[0]); });
    m_ap.separator("Common options (INPUT and OUTPUT may be - for standard input/output, the default):");
    m_ap.arg("--help", &m_help).help("Print this help and exit");
    m_ap.arg("-o %s:OUTPUT", &m_output).help("Output file (default -, standard output); format from the extension");
    m_ap.arg("--format %s:FMT", &m_format)
        .help("Format on standard output: exr (float32, uncompressed; the default), pfm, hdr, tiff, png "
              "(a file's is its name's: a --format that contradicts -o's name is an error)");
    m_ap.arg("-d %s:TYPE", &m_dtype_text)
        .help("Data type of the output, file or stream: half, float (EXR's default), uint8 (PNG's, "
              "JPEG's, DPX's), uint16, and uint10, uint12 for DPX and TIFF");
    m_ap.arg("--compression %s:NAME", &m_compression)
        .help("NAME[:LEVEL]: EXR none (the default, but piz for -d half files), rle, zip, zips, piz, "
              "pxr24, b44, b44a, dwaa, dwab (zip:1-9, dwaa:45); PNG rle (the default), huffman (zlib's "
              "strategies), auto (rle or huffman for each piece of rows, whichever its runs favour: "
              "hdrdither's default for dithered codes), zip:0-9 (zlib level); "
              "TIFF none (default), lzw, zip[:1-9]");
    m_ap.arg("--quality %s:Q", &m_quality_text).help("JPEG quality, 1-100 (default 98)");
    m_ap.arg("-v", &m_verbose).help("Verbose: per-stage timings and image statistics on stderr");
    m_ap.arg("--threads %s:N", &m_threads_text).help("Threads to use (default 0 = all cores)");
    m_ap.arg("--colorconfig %s:FILE", &m_colorconfig)
        .help("OCIO config: a file, or ocio://default, ocio://cg-config-v1.0.0_aces-v1.3_ocio-v2.1, "
              "ocio://studio-config-v1.0.0_aces-v1.3_ocio-v2.1 (default $OCIO, else hdrfilm's "
              "ocio/config.ocio)");
    m_ap.arg("--colorconfig-info", &m_colorconfig_info)
        .help("Print the config's path, profile, colour spaces (aliases, roles), displays and views, and exit");
    m_ap.arg("--colorspace %s:NAME", &m_colorspace)
        .help("Colour space of the input (name, alias or role), overriding its tag (untagged: the "
              "config's scene_linear role)");
    m_ap.arg("--layer %s:NAME", &m_layer)
        .help("Colour is the layer's NAME.R, NAME.G, NAME.B (or NAME.Y), alpha its NAME.A, e.g. "
              "diffuse (default: the unprefixed R, G, B or Y, and A); every other channel is data, "
              "passed through untouched");
    m_ap.arg("--keep-channels", &m_keep_channels)
        .help("Write the data channels into an 8- or 16-bit TIFF too (PNG, JPEG, DPX and integer "
              "TIFF keep colour and alpha only; EXR and float TIFF keep every channel)");
    m_ap.arg("--nonfinite %s:MODE", &m_nonfinite_text)
        .help("NaN/Inf pixels: fix (3x3 finite mean, the default), black, error, keep");
    m_ap.arg("--max-pixels %s:N", &m_max_pixels_text)
        .help("Refuse larger images before allocating (default 2^30)");
    m_ap.arg("--max-memory %s:SIZE", &m_max_memory_text)
        .help("Refuse a frame whose work would need more memory, before allocating it, in one "
              "line giving what it needs (bytes, or with K, M, G; default half the physical memory)");
    m_ap.arg("--frames %s:SPEC", &m_frames_text)
        .help("Frames of a pattern INPUT (f.#.exr, f.@@.exr, f.%04d.exr): 1001-1100, 1-100x2, "
              "1,5,9-12 (default: every file that matches)");
    m_ap.arg("--progress", &m_progress).help("Show frame i of N, frames/s and time left (default: "
                                             "on a terminal, for several frames or a long run)");
    m_ap.arg("--no-progress", &m_no_progress).help("Never show progress");
    m_ap.arg("--version", &m_version).help("Print the version and exit");
    m_ap.arg("--list %s:OPTION", &m_list)
        .help("Print the values OPTION takes, one per line, and exit: colorspace, display, view "
              "(of --display), and this tool's named values (for shell completion)");
    list_values("--nonfinite", kNonfinitePolicies);
    list_values("--format", kStreamFormats);
}

void Tool::list_values(const std::string& option, std::vector<std::string> names)
{
    m_values.emplace_back(option, std::move(names));
}

void Tool::print_list()
{
    std::string opt = Strutil::starts_with(m_list, "-") ? m_list : "--" + m_list;
    std::vector<std::string> out;
    auto known = std::find_if(m_values.begin(), m_values.end(),
                              [&](const auto& v) { return v.first == opt; });
    if (known != m_values.end()) {
        out = known->second;
    } else if (opt == "--colorspace" || opt == "--display" || opt == "--view") {
        OCIO::ConstConfigRcPtr c = colors().config();
        if (opt == "--colorspace") {
            for (int i = 0; i < c->getNumColorSpaces(); ++i)
                out.emplace_back(c->getColorSpaceNameByIndex(i));
        } else if (opt == "--display") {
            for (int i = 0; i < c->getNumDisplays(); ++i)
                out.emplace_back(c->getDisplay(i));
        } else {
            // The views of the display on the command line, else the default's.
            auto d = std::find(m_args.begin(), m_args.end(), "--display");
            const std::string display = d != m_args.end() && d + 1 != m_args.end()
                                            ? *(d + 1) : c->getDefaultDisplay();
            for (int i = 0; i < c->getNumViews(display.c_str()); ++i)
                out.emplace_back(c->getView(display.c_str(), i));
        }
    } else {
        std::vector<std::string> have = {"colorspace", "display", "view"};
        for (const auto& v : m_values)
            have.push_back(v.first.substr(2));
        usage_error("--list: " + m_name + " lists no values of '" + m_list + "' (it lists: " +
                    Strutil::join(have, ", ") + ")");
    }
    for (const auto& name : out)
        std::printf("%s\n", name.c_str());
    std::exit(kExitOk);
}

void Tool::list_option(const std::string& option, const std::string& help,
                       std::vector<std::string>* values)
{
    // OIIO's ArgParse has no option of several values: these are taken out
    // of argv before it parses; the entry here is for --help.
    m_ap.arg((option + " FILE...").c_str()).help(help);
    m_lists.emplace_back(option, values);
}

OIIO::ArgParse::Arg& Tool::file_arg(const std::string& option, const std::string& meta,
                                    std::string* target)
{
    m_files.push_back(target);
    return m_ap.arg((option + " %s:" + meta).c_str(), target);
}

void Tool::check_patterns() const
{
    // Every name with a frame marker is one pattern, by sequence.h's rules
    // (one marker, zero-padded): frame_name() fills in the first marker
    // only, and a second one went into the names as text (q.0001.#.exr).
    std::vector<std::string> names = m_positional;
    if (m_output != "-")
        names.push_back(m_output);
    for (const auto& l : m_lists)
        names.insert(names.end(), l.second->begin(), l.second->end());
    // A tool's own file options too (hdrtonemap's --stats-out 'st.#.json'
    // writes frame_name()'s files, which would keep a second marker as
    // text: st.0001.#.json).
    for (const std::string* f : m_files)
        if (!f->empty())
            names.push_back(*f);
    for (const auto& name : names) {
        FramePattern p;
        std::string err;
        if (has_frame_pattern(name) && !parse_frame_pattern(name, p, err))
            usage_error(name + ": " + err);
    }
}

bool Tool::list_has_pattern() const
{
    return std::any_of(m_lists.begin(), m_lists.end(), [](const auto& l) {
        return std::any_of(l.second->begin(), l.second->end(), has_frame_pattern);
    });
}

bool Tool::given(const std::string& option) const
{
    return std::find(m_args.begin(), m_args.end(), option) != m_args.end();
}

void Tool::parse(int argc, const char** argv)
{
    m_ap.epilog("\nExample:\n    " + m_example + "\n\n");
    std::vector<const char*> args;
    for (int i = 0; i < argc; ++i) {
        m_args.emplace_back(argv[i]);
        auto list = std::find_if(m_lists.begin(), m_lists.end(),
                                 [&](const auto& l) { return l.first == argv[i]; });
        if (i == 0 || list == m_lists.end()) {
            args.push_back(argv[i]);
            continue;
        }
        // The values: the next word, and those after it that end as the
        // first does (".json"), so that an INPUT may follow.
        const size_t before = list->second->size();
        if (i + 1 < argc && argv[i + 1][0] != '-') {
            const std::string first = argv[++i];
            list->second->push_back(first);
            const std::string ext = Filesystem::extension(first);
            while (!ext.empty() && i + 1 < argc && argv[i + 1][0] != '-'
                   && Strutil::iends_with(argv[i + 1], ext))
                list->second->emplace_back(argv[++i]);
        }
        if (list->second->size() == before)
            usage_error(list->first + " needs at least one FILE");
    }
    if (m_ap.parse_args(int(args.size()), args.data()) < 0)
        usage_error(m_ap.geterror());
    if (m_help) {
        m_ap.print_help();
        std::exit(kExitOk);
    }
    if (m_version) {
        std::printf("%s (hdrfilm) %s\n", m_name.c_str(), version());
        std::exit(kExitOk);
    }
    route_ocio_log(m_name, m_verbose);
    if (m_colorconfig_info) {
        colors().print_info(stdout);
        std::exit(kExitOk);
    }
    if (!m_list.empty())
        print_list();
    for (auto& n : m_nums)
        if (given(n.option))
            n.set(n.text);
    m_inputs = m_positional.empty() ? std::vector<std::string>{"-"} : m_positional;
    m_input = m_inputs[0];
    if (m_inputs.size() > 1 && std::count(m_inputs.begin(), m_inputs.end(), "-"))
        usage_error("standard input (-) is a stream of its own: give it alone");
    check_patterns();
    if (given("--frames")) {
        std::string err;
        if (!parse_frames(m_frames_text, m_frames, err))
            usage_error("--frames: '" + m_frames_text + "': " + err);
        if (!m_positional.empty() && std::none_of(m_inputs.begin(), m_inputs.end(), has_frame_pattern))
            usage_error("--frames selects frames of a pattern INPUT (f.#.exr); none given");
        // Standard input is a stream, whose frames come as they are; a list
        // option's pattern is the one use of --frames without an INPUT
        // (hdrtonemap --stats-in 'st.#.json' --frames A-B: docs/farm.md).
        if (m_positional.empty() && !list_has_pattern())
            usage_error("--frames selects frames of a pattern INPUT (f.#.exr); standard input has none");
    }
    if (m_progress && m_no_progress)
        usage_error("--progress and --no-progress are alternatives; give one");
    if (m_output.empty())
        usage_error("-o needs a file name (or - for standard output)");
    m_nonfinite = choice("--nonfinite", m_nonfinite_text, kNonfinitePolicies);
    m_threads = int(integer("--threads", m_threads_text, 0, 1024));
    m_max_pixels = integer("--max-pixels", m_max_pixels_text, 1, int64_t(1) << 40);
    if (given("--max-memory")) {
        int64_t bytes = 0;
        if (!parse_bytes(m_max_memory_text, bytes))
            usage_error("--max-memory: '" + m_max_memory_text + "' is not a size (bytes, or 512M, 4G)");
        set_memory_limit(bytes);
    }
    if (!m_format.empty()) {
        std::string f = Strutil::lower(m_format);
        if (f == "tif")
            f = "tiff";
        if (f == "jpg")
            f = "jpeg";
        if (std::find(kStreamFormats.begin(), kStreamFormats.end(), f) == kStreamFormats.end())
            usage_error("--format: '" + m_format + "' is not exr, pfm, hdr, tiff, png, jpeg, pnm or dpx");
        m_format = f;
    }
    check_output_name();

    if (given("-d") && !parse_data_type(m_dtype_text, m_dtype, m_dtype_bits))
        usage_error("-d: '" + m_dtype_text + "' is not " + data_type_list());
    if (given("--quality"))
        m_quality = int(integer("--quality", m_quality_text, 1, 100));
    if (given("--compression") && m_compression.empty())
        usage_error("--compression needs a NAME");
    if (!m_colorspace.empty())
        colorspace_arg("--colorspace", m_colorspace);

    std::signal(SIGPIPE, SIG_IGN);  // a closed pipe is reported as EPIPE
    // A frame between tools is tens of MiB, and Linux's pipe holds 64 KiB:
    // each end woke the other some 400 times a frame.  256 KiB cuts that
    // fourfold.  Not more: a user's pipes share a budget
    // (/proc/sys/fs/pipe-user-pages-soft, 64 MiB by default), past which
    // Linux gives that user's new pipes two pages each; at 256 KiB, 64
    // four-pipe chains run at once on one node before that.  Either end may
    // set it; a refusal leaves the pipe as it was.
#ifdef F_SETPIPE_SZ
    for (int fd : {0, 1}) {
        struct stat st;
        if (fstat(fd, &st) == 0 && S_ISFIFO(st.st_mode) && fcntl(fd, F_GETPIPE_SZ) < kPipeBytes)
            (void)fcntl(fd, F_SETPIPE_SZ, kPipeBytes);
    }
#endif
    // Each removes the pending temporary, then ends the process as the
    // signal would.  A signal the tool was started with ignored stays
    // ignored: nohup's SIGHUP, and SIGINT of a shell's background job
    // (POSIX, "Shell Command Language", 2.11), as every program keeps them.
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
        struct sigaction now {};
        if (sigaction(sig, nullptr, &now) == 0 && now.sa_handler == SIG_IGN)
            continue;
        std::signal(sig, on_fatal_signal);
    }
    OIIO::attribute("threads", m_threads);
    OIIO::attribute("exr_threads", m_threads);
    m_timer.start();
}

void Tool::check_output_name() const
{
    // A file's format is its name's (oiiotool's rule): a name no writer
    // knows, or a --format that contradicts it, is a usage error before any
    // input is read, not a failure (or a silent EXR) once the frame is made.
    // (A folder is the writer's to refuse: "is a folder".)
    if (m_output == "-" || Filesystem::is_directory(m_output))
        return;
    std::string err;
    const std::string fmt = output_format(m_output, err);
    if (fmt.empty())
        usage_error(m_output + ": " + err);
    // --format names standard output's format; for a file it would not
    // apply, so one that says otherwise than the name is refused.
    if (!m_format.empty() && m_format != fmt)
        usage_error("--format " + m_format + " contradicts -o " + m_output + " (" + fmt +
                    " by its name; --format is for standard output)");
}

double Tool::number(const char* option, const std::string& text, double lo, double hi) const
{
    double v = 0;
    if (!parse_real(text, v))
        usage_error(std::string(option) + ": '" + text + "' is not a number");
    if (v < lo || v > hi)
        usage_error(Strutil::fmt::format("{}: {} is out of range [{}, {}]", option, text, lo, hi));
    return v;
}

int64_t Tool::integer(const char* option, const std::string& text, int64_t lo, int64_t hi) const
{
    int64_t v = 0;
    if (!parse_whole(text, v))
        usage_error(std::string(option) + ": '" + text + "' is not a whole number");
    if (v < lo || v > hi)
        usage_error(Strutil::fmt::format("{}: {} is out of range [{}, {}]", option, text, lo, hi));
    return v;
}

void Tool::fail(const std::string& file, const std::string& what) const
{
    if (m_loop)
        loop_exit(m_loop, m_name + ": " + file + ": " + what, kExitRuntime);
    remove_pending_temporary();  // a file kept for the run (hdrfilter's --write-every)
    std::fprintf(stderr, "%s: %s: %s\n", m_name.c_str(), file.c_str(), what.c_str());
    std::exit(kExitRuntime);
}

void Tool::usage_error(const std::string& what) const
{
    if (m_loop)
        loop_exit(m_loop, m_name + ": " + what + " (try '" + m_name + " --help')", kExitUsage);
    remove_pending_temporary();
    std::fprintf(stderr, "%s: %s (try '%s --help')\n", m_name.c_str(), what.c_str(),
                 m_name.c_str());
    std::exit(kExitUsage);
}

void Tool::warn(const std::string& what) const
{
    const std::string line = m_name + ": warning: " + what;
    if (m_loop)
        loop_warn(m_loop, line);  // above the progress line, if shown
    else
        std::fprintf(stderr, "%s\n", line.c_str());
}

void Tool::mark(const std::string& stage)
{
    double now = m_timer();
    if (m_verbose)
        std::fprintf(stderr, "%s: %-28s %8.1f ms\n", m_name.c_str(), stage.c_str(),
                     1000.0 * (now - m_last_mark));
    m_last_mark = now;
}

void Tool::describe(const std::string& label, const ImageBuf& img) const
{
    if (!m_verbose)
        return;
    const ImageSpec& s = img.spec();
    std::fprintf(stderr, "%s: %s: %dx%d, %d channels (%s), %s\n", m_name.c_str(),
                 label.c_str(), s.width, s.height, s.nchannels,
                 Strutil::join(s.channelnames, ",").c_str(),
                 s.get_string_attribute("oiio:ColorSpace").c_str());
    // -v's own pass over the image, left out of the stage under way (as
    // the colour config's loading is): a stage's time is the tool's work on
    // the frame, with or without -v.
    const double t0 = m_timer();
    auto st = ImageBufAlgo::computePixelStats(img, {}, m_threads);
    for (int c = 0; c < s.nchannels; ++c)
        std::fprintf(stderr, "%s:   %-4s min %-12.6g mean %-12.6g max %-12.6g\n",
                     m_name.c_str(), s.channel_name(c).c_str(), st.min[c], st.avg[c],
                     st.max[c]);
    if (std::this_thread::get_id() == m_owner)
        m_last_mark += m_timer() - t0;
}

void Tool::describe_roles(const ImageSpec& spec, const ChannelRoles& roles) const
{
    if (!m_verbose)
        return;
    auto names = [&](const std::vector<int>& idx) {
        std::vector<std::string> out;
        for (int c : idx)
            out.push_back(spec.channel_name(c));
        return out.empty() ? std::string("none") : Strutil::join(out, ",");
    };
    std::fprintf(stderr, "%s:   channels: colour %s%s, alpha %s, data %s\n", m_name.c_str(),
                 names(roles.colour).c_str(), roles.luminance() ? " (luminance)" : "",
                 roles.alpha >= 0 ? spec.channel_name(roles.alpha).c_str() : "none",
                 names(roles.data).c_str());
}

const ColorConfig& Tool::colors()
{
    if (!m_colors_loaded) {
        const double t0 = m_timer();
        std::string path = m_colorconfig.empty() ? default_config_path() : m_colorconfig;
        std::string err;
        if (!m_colors.load(path, err))
            fail(path, err);
        m_colors_loaded = true;
        // Its own line under -v, and not part of the stage under way:
        // loading the config is start-up, not the work on the frame during
        // which it may first be needed.
        const double t = m_timer() - t0;
        m_last_mark += t;
        if (m_verbose)
            std::fprintf(stderr, "%s: colour config %s%s loaded in %.1f ms\n", m_name.c_str(),
                         path.c_str(),
                         path == m_colors.path() ? "" : (" (" + m_colors.path() + ")").c_str(),
                         m_colors.load_ms());
    }
    return m_colors;
}

std::string Tool::colorspace_arg(const std::string& option, const std::string& name)
{
    // The names come from the config (--colorconfig): one it lacks is a
    // mistake on the command line, as an unknown --op is, found before
    // any input is read.
    std::string cs = colors().find(name);
    if (cs.empty())
        usage_error(colors().path() + ": unknown colour space '" + name + "' (" + option + ")");
    return cs;
}

std::string Tool::input_colorspace(ImageBuf& img, const std::string& label)
{
    const std::string& name = label.empty() ? m_input : label;
    std::string tag = img.spec().get_string_attribute("oiio:ColorSpace", kDefaultColorSpace);
    std::string cs = colors().find(tag);
    if (cs.empty())
        fail(name, "unknown colour space '" + tag + "' (not in " + colors().path() + ")");
    img.specmod().attribute("oiio:ColorSpace", cs);
    return cs;
}

ImageBuf Tool::read_input()
{
    ImageBuf img;
    std::string err;
    ReadOptions ro;
    ro.max_pixels = m_max_pixels;
    ro.frame_copies = m_frame_copies;
    if (!read_image(m_input, img, err, ro))
        fail(m_input, err);
    mark("read " + m_input);
    return finish_input(std::move(img));
}

ImageBuf Tool::finish_input(ImageBuf img, const std::string& label, const std::string& place)
{
    const std::string& name = label.empty() ? m_input : label;
    if (!m_colorspace.empty())
        img.specmod().attribute("oiio:ColorSpace", m_colorspace);
    int64_t bad = repair_nonfinite(img, m_nonfinite, m_threads);
    if (bad > 0) {
        const bool one = bad == 1;
        const char* pixels = one ? "pixel" : "pixels";
        switch (m_nonfinite) {
        case Nonfinite::Error:
            fail(name, Strutil::fmt::format("{} {} {} NaN or Inf (--nonfinite error){}", bad, pixels,
                                            one ? "is" : "are", place));
        case Nonfinite::Keep:
            warn(Strutil::fmt::format("{}: {} {} {} NaN or Inf, kept (--nonfinite keep)", name, bad, pixels,
                                      one ? "is" : "are"));
            break;
        case Nonfinite::Fix:
            warn(Strutil::fmt::format("{}: {} NaN/Inf {} replaced by {} finite 3x3 mean", name, bad, pixels,
                                      one ? "its" : "their"));
            break;
        case Nonfinite::Black:
            warn(Strutil::fmt::format("{}: {} NaN/Inf {} set to black", name, bad, pixels));
            break;
        }
    }
    mark("check non-finite");
    describe("input " + name, img);
    return img;
}

WriteOptions Tool::write_options(WriteOptions opt, const std::string& output) const
{
    if (output == "-" && opt.format.empty())
        opt.format = m_format;  // --format is for standard output
    if (m_dtype != TypeUnknown) {
        opt.dtype = m_dtype;
        opt.bits = m_dtype_bits;
    }
    if (!m_compression.empty())
        opt.compression = m_compression;
    if (m_quality)
        opt.quality = m_quality;
    const std::string fmt = !opt.format.empty() ? opt.format
                            : output == "-"     ? "exr"
                                                : format_from_extension(output);
    std::string err;
    if (!check_write_options(fmt, opt, err))
        usage_error(err);
    return opt;
}

bool Tool::fit_half(ImageBuf& img, const WriteOptions& opt, const std::string& label,
                    std::string& err) const
{
    if (opt.dtype != TypeHalf)
        return true;
    // Half's largest finite value is 65504 (IEEE 754 binary16); beyond it
    // the conversion gives Inf, so --nonfinite decides (fit_half_range()).
    const int64_t n = fit_half_range(img, m_nonfinite, m_threads);
    if (n == 0)
        return true;
    const std::string what = Strutil::fmt::format("{} values beyond +-65504, half's largest", n);
    switch (m_nonfinite) {
    case Nonfinite::Error:
        err = what + " (-d half, --nonfinite error)";
        return false;
    case Nonfinite::Keep:
        warn(label + ": " + what + ", written as Inf (--nonfinite keep)");
        break;
    case Nonfinite::Fix:
        warn(label + ": " + what + ", clamped to +-65504 (-d half)");
        break;
    case Nonfinite::Black:
        warn(label + ": " + what + ", set to 0 (-d half, --nonfinite black)");
        break;
    }
    return true;
}

bool Tool::fit_channels(const ImageBuf& img, ImageBuf& kept, const std::string& fmt,
                        const WriteOptions& opt, const std::string& output) const
{
    std::vector<std::string> dropped;
    bool made = !holds_data_channels(fmt, opt.dtype, m_keep_channels)
                && keep_display_channels(img, kept, m_layer, dropped);
    // Radiance HDR, PFM and PNM hold colour alone: alpha goes too, and the
    // colour (associated with it, as the tools keep it) is the image over
    // black.
    const bool colour_only = fmt == "hdr" || fmt == "pfm" || fmt == "pnm";
    if (const ImageSpec& cur = (made ? kept : img).spec(); colour_only && cur.alpha_channel >= 0) {
        std::vector<int> order;
        std::vector<std::string> names;
        for (int c = 0; c < cur.nchannels; ++c)
            if (c != cur.alpha_channel)
                order.push_back(c), names.push_back(cur.channel_name(c));
        dropped.push_back(cur.channel_name(cur.alpha_channel));
        ImageBuf colour;
        ImageBufAlgo::channels(colour, made ? kept : img, int(order.size()), order, {}, names);
        colour.specmod().alpha_channel = -1;
        kept = std::move(colour);
        made = true;
    }
    if (fmt == "hdr" && (made ? kept : img).nchannels() < 3) {
        // Radiance HDR holds RGB only: a luminance image goes as its grey.
        ImageBuf rgb;
        ImageBufAlgo::channels(rgb, made ? kept : img, 3, {0, 0, 0}, {}, {"R", "G", "B"});
        kept = std::move(rgb);
        made = true;
    }
    if (dropped.empty())
        return made;
    std::string f = fmt == "tiff" ? "an integer TIFF" : Strutil::upper(fmt);
    std::string names = Strutil::join(dropped, ", ");
    if (m_verbose)
        std::fprintf(stderr, "%s: %s: data channels dropped: %s\n", m_name.c_str(), output.c_str(),
                     names.c_str());
    if (m_channels_warned.exchange(true))
        return true;
    if (dropped.size() > 4)
        names = Strutil::join(std::vector<std::string>(dropped.begin(), dropped.begin() + 3), ", ")
                + Strutil::fmt::format(" and {} more (-v lists them)", dropped.size() - 3);
    warn(Strutil::fmt::format("{}: {} keeps colour {}only: dropped {} (EXR keeps every "
                              "channel{})", output, f, colour_only ? "" : "and alpha ", names,
                              fmt == "tiff" ? ", and TIFF with --keep-channels" : ""));
    return true;
}

void Tool::write_output(const ImageBuf& input, WriteOptions opt, const std::string& path)
{
    const std::string& to = path.empty() ? m_output : path;
    opt = write_options(std::move(opt), to);
    std::string fmt = opt.format.empty() ? (to == "-" ? "exr" : format_from_extension(to))
                                         : opt.format;
    ImageBuf kept;
    const ImageBuf& img = fit_channels(input, kept, fmt, opt, to) ? kept : input;
    describe("output " + to, img);
    m_last_mark = m_timer();  // -v's write time: the encoding
    std::string err;
    ImageBuf fitted;
    const ImageBuf* out = &img;
    if (opt.dtype == TypeHalf) {
        fitted = img.copy(TypeFloat);
        if (!fit_half(fitted, opt, m_input, err))
            fail(m_input, err);
        out = &fitted;
    }
    if (!write_image(*out, to, opt, err))
        fail(to, err);
    mark("write " + to);
}

}  // namespace hdrfilm
