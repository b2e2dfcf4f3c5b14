// The command-line conventions every hdrfilm tool shares:
//
//   TOOL [options] [INPUT ...] [-o OUTPUT]      (INPUT and OUTPUT default to "-")
//
// --help, --version, -v, --threads, --colorconfig, --colorspace,
// --nonfinite, --max-pixels, --max-memory, --format, -d, --compression,
// --quality, --frames, --progress, --layer, --keep-channels; exit codes 0
// (success), 1 (bad input or I/O), 2 (usage); errors are one line:
// "tool: file: what is wrong".
//
// And the frame loop (run()), the one place where a tool meets a shot
// (docs/sequences.md): INPUT is a file, a stream of frames on standard input
// (concatenated OpenEXR or PFM files), a frame pattern (f.#.exr, f.@@.exr,
// f.%04d.exr; with --frames, or every file that matches) or several names;
// OUTPUT a file, the stream, or a pattern.  A reader thread decodes frame
// k+1 while the tool works on frame k and a writer thread encodes frame
// k-1: at most three frames in memory, whatever their number.
#pragma once

#include "hdrfilm/channels.h"
#include "hdrfilm/color.h"
#include "hdrfilm/imageio.h"
#include "hdrfilm/names.h"
#include "hdrfilm/nonfinite.h"

#include <OpenImageIO/argparse.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/timer.h>

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

namespace hdrfilm {

struct SequenceFile;  // sequence.h

enum ExitCode { kExitOk = 0, kExitRuntime = 1, kExitUsage = 2 };

/// One frame of a run.
struct Frame {
    OIIO::ImageBuf image;  ///< the input; the tool leaves its result here
    int index = 1;         ///< 1-based position in the run
    int number = 1;        ///< frame number: the file name's, else hdrfilm:Frame, else index
    /// Whether the number is known (from a name, the header, or a place
    /// after the first in a stream): then it is written to the output's
    /// header as hdrfilm:Frame, else the output carries none and a stream
    /// of such frames is numbered by position.
    bool numbered = false;
    std::string label;     ///< for messages: the file, "-", or "- (frame N)"
    std::string output;    ///< where the result goes: a file, or "-"
    bool write = true;     ///< false: nothing is written for this frame
    WriteOptions wopt;     ///< how it is written (run()'s options unless changed)
};
using FrameFn = std::function<void(Frame&)>;

class FrameLoop;
struct SniffedInput;  // samples.h
/// Within run(): the frames before the current one written, `message`
/// printed, exit with `code` (tool.cpp's fail and usage_error call it).
[[noreturn]] void loop_exit(FrameLoop* loop, const std::string& message, int code);
void loop_warn(FrameLoop* loop, const std::string& line);
/// Frame `index` (1-based) of a sequence of `total` files in a message, as
/// every error about one of them ends: " (frame 3 of 24)"; "" for a lone
/// file (its name says it all).
std::string frame_place(size_t index, size_t total);

/// hdrfilm's version, "MAJOR.MINOR.PATCH".
const char* version();

class Tool {
public:
    ~Tool();
    /// `example` is a pipeline shown at the end of --help.
    Tool(std::string name, std::string summary, std::string example);

    /// The parser, for the tool's own options (add them before parse()).
    OIIO::ArgParse& args() { return m_ap; }

    /// A number option bound to `target`, whose value is the default: after
    /// parse() it holds the given value, checked to lie in [lo, hi] (a usage
    /// error otherwise).  Integral targets take whole numbers.  Returns the
    /// parser's entry, for .help().
    template <class T>
    OIIO::ArgParse::Arg& num_arg(const std::string& option, const std::string& meta, T* target,
                                 double lo, double hi)
    {
        NumArg& n = m_nums.emplace_back();
        n.option = option;
        n.set = [this, option, target, lo, hi](const std::string& text) {
            if constexpr (std::is_integral_v<T>)
                *target = T(integer(option.c_str(), text, int64_t(lo), int64_t(hi)));
            else
                *target = T(number(option.c_str(), text, lo, hi));
        };
        return m_ap.arg((option + " %s:" + meta).c_str(), &n.text);
    }

    /// An option that takes one or more values (`--stats-in A.json B.json`):
    /// the word after it, and the words after that which end in the same
    /// extension (so an INPUT may follow).  It may be repeated.  A usage
    /// error if no value follows.  Add before parse().
    void list_option(const std::string& option, const std::string& help,
                     std::vector<std::string>* values);
    /// An option that names one file, bound to `target` (`--stats-out
    /// st.json`).  Its name may be a frame pattern (st.#.json), which
    /// parse() checks as it checks INPUT's and OUTPUT's: two markers, or
    /// '%4d', are a usage error.  Returns the parser's entry, for .help().
    OIIO::ArgParse::Arg& file_arg(const std::string& option, const std::string& meta,
                                  std::string* target);
    /// An option that names one of `table`'s values (names.h), bound to
    /// `target`, whose value is the default: after parse() it holds the
    /// value named (a usage error listing the names otherwise).  `--list`
    /// prints the names.  Returns the parser's entry, for .help().
    template <class E, size_t N>
    OIIO::ArgParse::Arg& choice_arg(const std::string& option, const std::string& meta,
                                    E* target, const Name<E> (&table)[N])
    {
        list_values(option, table);
        NumArg& n = m_nums.emplace_back();
        n.option = option;
        n.set = [this, option, target, &table](const std::string& text) {
            *target = choice(option.c_str(), text, table);
        };
        return m_ap.arg((option + " %s:" + meta).c_str(), &n.text);
    }
    /// The values `--list` prints for `option` (for shell completion):
    /// built in are colorspace, display and view (of the colour config, the
    /// views of --display or of the default display), nonfinite and format.
    void list_values(const std::string& option, std::vector<std::string> names);
    template <class E, size_t N> void list_values(const std::string& option, const Name<E> (&table)[N])
    {
        std::vector<std::string> names;
        for (const auto& n : table)
            names.emplace_back(n.name);
        list_values(option, std::move(names));
    }
    /// Whether the command line named `option` (after parse()).
    bool given(const std::string& option) const;

    /// Parses the command line; --help and --version exit 0, usage errors
    /// exit 2.  Sets up threads, signal handling and OIIO's attributes.
    void parse(int argc, const char** argv);

    // Number options: a usage error (exit 2) unless `text` is a number in
    // [lo, hi].  `option` names the option in the message.
    double number(const char* option, const std::string& text, double lo, double hi) const;
    int64_t integer(const char* option, const std::string& text, int64_t lo, int64_t hi) const;
    /// A name from `table` (names.h): a usage error listing the names unless
    /// `text` is one of them.
    template <class E, size_t N>
    E choice(const char* option, const std::string& text, const Name<E> (&table)[N]) const
    {
        E v{};
        if (!parse_name(table, text, v))
            usage_error(std::string(option) + ": '" + text + "' is not " + name_list(table));
        return v;
    }

    /// The frame loop: every frame of the inputs read (file, stream or
    /// sequence), checked as read_input() checks, given to `fn`, and written
    /// to its output (atomically for files, flushed frame by frame on the
    /// stream) with `opt`.  Reading, `fn` and writing overlap.  On bad input
    /// at frame k every frame before it is written whole, then the tool
    /// exits 1 naming frame k.  Returns the number of frames.
    int run(const FrameFn& fn, const WriteOptions& opt = {});
    /// The frame loop for frames a tool makes itself (hdrfilter's sample
    /// streams), one after another on this thread: `make` sets a frame's
    /// index, number, label and image; `next` says whether another follows.
    /// A frame goes to the writer as soon as it is made (before `next` waits
    /// for the source), in order; several frames to one file are refused
    /// before the first is written.  Returns the number of frames.
    int run_made(const FrameFn& make, const std::function<bool()>& next,
                 const WriteOptions& opt = {});
    /// For a tool that also reads sample streams (hdrfilter): whether INPUT
    /// is one, sniffed by its first bytes (a single file, or standard
    /// input); `in` then holds it open.  If not, run() reads the images,
    /// beginning with the bytes sniffed.  Exits 1 if INPUT cannot be read.
    bool sample_input(SniffedInput& in);
    /// Where frame `number` goes: OUTPUT's pattern filled in, or OUTPUT.
    std::string output_for(int number) const;
    /// Whether OUTPUT is a frame pattern.
    bool output_is_pattern() const;
    /// Why several frames (`n` if known) cannot go to the output, "" if they
    /// can: a pattern takes them, and so does standard output as an EXR or
    /// PFM stream; one plain file, or standard output in another format,
    /// holds one frame.
    std::string several_frames_refused(const WriteOptions& opt, int n = 0) const;
    /// Before a sequence's first frame is written, the outputs of an output
    /// pattern: no frame number twice, no output that is a folder, none that
    /// is an input frame read after it (exits as fail() does).
    void check_sequence_outputs(const std::vector<SequenceFile>& files) const;
    /// A pattern's file for frame `number`, claimed in `outputs` by the frame
    /// about to write it: one claimed already would be overwritten, which
    /// fails naming `label` (fail()).  Nothing for other outputs.
    void claim_output(std::set<std::string>& outputs, const std::string& label, int number) const;

    /// Reads INPUT as float, applies --colorspace and --nonfinite (with one
    /// warning naming the count), reports under -v.  Exits 1 on failure.
    OIIO::ImageBuf read_input();

    /// The policies of read_input() (--colorspace, --nonfinite, -v) for an
    /// image the tool read itself.  Exits 1 under --nonfinite error, the
    /// message ending in `place` (a sequence's frame_place()).
    OIIO::ImageBuf finish_input(OIIO::ImageBuf img, const std::string& label = "",
                                const std::string& place = "");

    /// --max-pixels.
    int64_t max_pixels() const { return m_max_pixels; }
    /// How many float copies of a frame the tool's work holds at its peak,
    /// the frame included (measured: docs/scale.md); --max-memory weighs
    /// each frame times this at its header, before its pixels are read.
    void set_frame_copies(double n) { m_frame_copies = n; }
    double frame_copies() const { return m_frame_copies; }

    /// Writes OUTPUT, or `path` if given (a frame's file of an OUTPUT
    /// pattern: output_for()); --format applies to standard output.  Exits 1
    /// on failure.
    void write_output(const OIIO::ImageBuf& img, WriteOptions opt = {}, const std::string& path = "");

    /// How `output` is written: `opt` (the tool's own choice) with -d,
    /// --compression and --quality over it, and --format on standard
    /// output; a usage error if that format cannot hold them (-d float to
    /// a .png).  run(), emit() and write_output() apply it.
    WriteOptions write_options(WriteOptions opt, const std::string& output) const;
    /// -d: the type (TypeUnknown when not given) and its bits (uint10: 10, else 0).
    OIIO::TypeDesc data_type() const { return m_dtype; }
    int data_bits() const { return m_dtype_bits; }
    /// --nonfinite.
    Nonfinite nonfinite() const { return m_nonfinite; }
    /// --layer: the layer whose R, G, B (or Y) and A are colour and alpha
    /// ("" = the unprefixed channels; channels.h).
    const std::string& layer() const { return m_layer; }

    /// The colour config (--colorconfig, else default_config_path(); a
    /// path or an ocio:// name), loaded once, on first use.  Exits 1 if it
    /// cannot be loaded.
    const ColorConfig& colors();

    /// The colour space `name` given to `option` (--to, --colorspace),
    /// resolved in the config by name, alias or role; a usage error (exit
    /// 2, naming the config and the option) if the config has none.
    std::string colorspace_arg(const std::string& option, const std::string& name);

    /// The input's colour space, resolved in the config by name, alias or
    /// role (exits 1 if unknown); `img`'s tag is set to the config's name.
    std::string input_colorspace(OIIO::ImageBuf& img, const std::string& label = "");

    /// Prints "tool: file: what" and exits 1 (within run(), after the
    /// frames before the current one are written).
    [[noreturn]] void fail(const std::string& file, const std::string& what) const;
    [[noreturn]] void usage_error(const std::string& what) const;
    void warn(const std::string& what) const;

    /// Under -v: one line with the time since the previous mark.
    void mark(const std::string& stage);
    /// Under -v: size, channels, colour space and per-channel min/mean/max.
    void describe(const std::string& label, const OIIO::ImageBuf& img) const;
    /// Under -v: which channels are colour, alpha and data (channels.h).
    void describe_roles(const OIIO::ImageSpec& spec, const ChannelRoles& roles) const;

    const std::string& name() const { return m_name; }
    bool verbose() const { return m_verbose; }
    int threads() const { return m_threads; }
    const std::string& input() const { return m_input; }
    const std::vector<std::string>& inputs() const { return m_inputs; }
    /// --frames (empty when not given).
    const std::vector<int>& frames() const { return m_frames; }
    /// Whether INPUT was named (else it is standard input by default).
    bool input_given() const { return !m_positional.empty(); }
    const std::string& output() const { return m_output; }
    /// "" when --format was not given.
    const std::string& format() const { return m_format; }

private:
    std::string m_name, m_summary, m_example;
    OIIO::ArgParse m_ap;
    std::vector<std::string> m_positional;
    std::vector<std::pair<std::string, std::vector<std::string>*>> m_lists;
    std::vector<const std::string*> m_files;  // file_arg()'s values
    bool list_has_pattern() const;  // a list option's value is a frame pattern
    // parse(): each INPUT, OUTPUT, list value and file_arg() value with a
    // frame marker is one valid pattern (a usage error naming it if not:
    // two markers, '%4d').
    void check_patterns() const;
    std::vector<std::pair<std::string, std::vector<std::string>>> m_values;  // list_values()
    std::string m_list;                                                     // --list
    [[noreturn]] void print_list();
    std::vector<std::string> m_args;
    struct NumArg {
        std::string option, text;
        std::function<void(const std::string&)> set;
    };
    std::deque<NumArg> m_nums;  // a deque: ArgParse keeps pointers to the texts
    std::string m_input = "-", m_output = "-";
    std::vector<std::string> m_inputs;  // as given, or {"-"}
    std::string m_frames_text;
    std::vector<int> m_frames;          // --frames
    bool m_progress = false, m_no_progress = false;
    // parse(): OUTPUT's name names a format, and --format (if given)
    // agrees with it (usage errors if not).
    void check_output_name() const;
    // A frame's output: its file (or "-"), whether it carries its number,
    // how it is written (`opt`, and --format on standard output).
    void set_output(Frame& f, const WriteOptions& opt) const;
    // run() on standard input whose first bytes `head` were read from `fd`
    // already (sample_input()'s), and the queue of run_made().
    int run(const FrameFn& fn, const WriteOptions& opt, int fd, std::string head);
    std::string m_head;
    void own_loop();  // emit()'s loop, made if none is under way
    void emit(Frame f, const WriteOptions& opt);
    void finish();
    FrameLoop* m_loop = nullptr;        // the loop under way, for fail()
    FrameLoop* m_own_loop = nullptr;    // emit()'s (owned; deleted in ~Tool or finish())
    friend class FrameLoop;
    std::string m_threads_text = "0", m_colorconfig, m_colorspace;
    std::string m_nonfinite_text = "fix", m_max_pixels_text = "1073741824";
    std::string m_format;
    std::string m_max_memory_text;  // --max-memory (memory.h holds the limit)
    // -d, --compression, --quality (write_options()); fit_half() applies
    // --nonfinite to values beyond half's range before a half write: false
    // and `err` under --nonfinite error.
    std::string m_dtype_text, m_compression, m_quality_text;
    OIIO::TypeDesc m_dtype = OIIO::TypeUnknown;
    int m_dtype_bits = 0, m_quality = 0;
    bool fit_half(OIIO::ImageBuf& img, const WriteOptions& opt, const std::string& label,
                  std::string& err) const;
    // --layer, --keep-channels; fit_channels() puts `img`'s colour and
    // alpha only into `kept` (true) for a format that cannot hold data
    // channels (channels.h), with one warning per run naming what it
    // dropped (-v: every frame's, in full).
    std::string m_layer;
    bool m_keep_channels = false;
    mutable std::atomic<bool> m_channels_warned{false};
    bool fit_channels(const OIIO::ImageBuf& img, OIIO::ImageBuf& kept, const std::string& fmt,
                      const WriteOptions& opt, const std::string& output) const;
    bool m_verbose = false, m_version = false, m_help = false, m_colorconfig_info = false;
    int m_threads = 0;
    Nonfinite m_nonfinite = Nonfinite::Fix;
    int64_t m_max_pixels = int64_t(1) << 30;
    double m_frame_copies = 1;
    ColorConfig m_colors;
    bool m_colors_loaded = false;
    OIIO::Timer m_timer;
    // mutable: describe() (const) leaves its own time out of the stage under
    // way, when called on the tool's own thread (the frame loop's writer
    // thread describes output frames: its time is the write's, timed apart).
    mutable double m_last_mark = 0;
    std::thread::id m_owner = std::this_thread::get_id();
};

}  // namespace hdrfilm
