// The frame loop every tool runs (Tool::run, tool.h; docs/sequences.md).
//
// Three threads and two hand-over slots of one frame each:
//
//   reader thread --slot--> main thread (the tool's work) --slot--> writer thread
//
// The reader decodes frame k+1 only once the main thread has taken frame k,
// and the main thread hands frame k to the writer only once the writer has
// taken frame k-1, so a run holds at most three frames (the one being read,
// the one being worked on, the one being written) whatever its length, and
// on a two-core machine decoding, the tool's work and encoding overlap.
// pfstools streams frames through its pipes the same way, one process per
// stage; here each process's stages also overlap.
#include "hdrfilm/channels.h"
#include "hdrfilm/framestream.h"
#include "hdrfilm/imageio.h"
#include "hdrfilm/samples.h"
#include "hdrfilm/sequence.h"
#include "hdrfilm/tool.h"

#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>

namespace hdrfilm {

using namespace OIIO;
using Strutil::fmt::format;

namespace {

/// A hand-over between two threads that holds at most one item.
template <class T> class Slot {
public:
    /// Waits until the slot is empty, then fills it; false if the taker
    /// has gone (cancel()).
    bool put(T v)
    {
        std::unique_lock<std::mutex> lk(m_m);
        m_cv.wait(lk, [&] { return !m_full || m_cancelled; });
        if (m_cancelled)
            return false;
        m_item = std::move(v);
        m_full = true;
        m_cv.notify_all();
        return true;
    }
    /// Waits for an item; false once the giver has closed the slot and it
    /// is empty.
    bool take(T& v)
    {
        std::unique_lock<std::mutex> lk(m_m);
        m_cv.wait(lk, [&] { return m_full || m_closed; });
        if (!m_full)
            return false;
        v = std::move(m_item);
        m_item = T();
        m_full = false;
        m_cv.notify_all();
        return true;
    }
    /// Waits until an item is waiting or the slot is closed; true if an
    /// item waits and `pred` holds for it (the item stays in the slot).
    template <class P> bool peek(P pred)
    {
        std::unique_lock<std::mutex> lk(m_m);
        m_cv.wait(lk, [&] { return m_full || m_closed; });
        return m_full && pred(m_item);
    }
    void close()
    {
        std::lock_guard<std::mutex> lk(m_m);
        m_closed = true;
        m_cv.notify_all();
    }
    void cancel()
    {
        std::lock_guard<std::mutex> lk(m_m);
        m_cancelled = true;
        m_cv.notify_all();
    }

private:
    std::mutex m_m;
    std::condition_variable m_cv;
    T m_item{};
    bool m_full = false, m_closed = false, m_cancelled = false;
};

struct ReadItem {
    Frame frame;
    std::string error, error_label;  // set: reading failed here
};

double now_seconds()
{
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

/// The self-updating line on stderr: frame i of N, frames/s, time left.
/// Drawn as frames are written, and by a ticker every half second, so that
/// a run whose frame takes long (a render's sample stream, a large frame)
/// shows its line after about 2 s and keeps it moving.
class Progress {
public:
    ~Progress() { end(); }
    void init(const std::string& tool, bool forced, bool allowed, int total)
    {
        end();
        m_tool = tool;
        m_forced = forced;
        m_allowed = forced || (allowed && isatty(2));
        m_total = total;
        m_start = now_seconds();
        m_done = 0;
        m_stop = false;
        if (m_allowed)
            m_ticker = std::thread([this] {
                std::unique_lock<std::mutex> lock(m_mutex);
                while (!m_cv.wait_for(lock, std::chrono::milliseconds(500), [this] { return m_stop; }))
                    draw(false);
            });
    }
    void frame_done(int done)
    {
        if (!m_allowed)
            return;
        std::lock_guard<std::mutex> lock(m_mutex);
        m_done = done;
        draw(true);
    }
    /// Prints `line` (and a newline) on stderr, above the progress line.
    void say(const std::string& line)
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        if (m_shown)
            std::fputs("\r\033[K", stderr);
        m_shown = false;
        std::fprintf(stderr, "%s\n", line.c_str());
    }
    /// Ends the line (and the ticker).
    void end()
    {
        if (m_ticker.joinable()) {
            {
                std::lock_guard<std::mutex> lock(m_mutex);
                m_stop = true;
            }
            m_cv.notify_all();
            m_ticker.join();
        }
        if (m_shown)
            std::fputc('\n', stderr);
        m_shown = false;
    }

private:
    // (m_mutex held.)  `frame`: a frame has just been written.
    void draw(bool frame)
    {
        const double t = now_seconds(), elapsed = t - m_start;
        // Shown for a run of several frames, or one that lasts; then at
        // most about 8 times a second, and always for the last frame.
        if (!m_forced && !(m_total > 1 || m_done > 1 || elapsed > 2))
            return;
        if (frame && t - m_last < 0.125 && m_done != m_total)
            return;
        m_last = t;
        std::string line;
        if (m_done == 0) {  // the first frame still under way
            line = format("{}: frame 1", m_tool);
            if (m_total > 0)
                line += format(" of {}", m_total);
            line += format(", {:.0f} s", elapsed);
        } else {
            const double fps = m_done / std::max(elapsed, 1e-9);
            line = format("{}: frame {}", m_tool, m_done);
            if (m_total > 0)
                line += format(" of {}", m_total);
            line += format(", {:.2f} frames/s", fps);
            if (m_total > 0 && m_done < m_total)
                line += format(", {:.0f} s left", (m_total - m_done) / std::max(fps, 1e-9));
        }
        std::fprintf(stderr, "\r%s\033[K", line.c_str());
        std::fflush(stderr);
        m_shown = true;
    }

    std::string m_tool;
    bool m_forced = false, m_allowed = false, m_shown = false, m_stop = false;
    int m_total = 0, m_done = 0;
    double m_start = 0, m_last = 0;
    std::mutex m_mutex;
    std::condition_variable m_cv;
    std::thread m_ticker;
};

}  // namespace

class FrameLoop {
public:
    explicit FrameLoop(Tool& t) : tool(t) {}
    ~FrameLoop()
    {
        if (m_reader.joinable())
            m_reader.join();
        if (m_writer.joinable()) {
            m_wslot.close();
            m_writer.join();
        }
    }

    Tool& tool;
    Progress progress;

    // ---- the writer
    void emit(Frame f)
    {
        if (!m_writer.joinable())
            m_writer = std::thread([this] { write_frames(); });
        if (m_wfailed.load() || !m_wslot.put(std::move(f)))
            fail_written();
    }
    /// Waits until every frame handed over is written.
    void drain()
    {
        if (m_writer.joinable()) {
            m_wslot.close();
            m_writer.join();
        }
    }
    bool write_failed() const { return m_wfailed.load(); }
    [[noreturn]] void fail_written()
    {
        drain();
        loop_exit(this, tool.name() + ": " + m_werror, kExitRuntime);
    }

    // ---- the reader
    void start_files(std::vector<SequenceFile> files)
    {
        m_reader = std::thread([this, files = std::move(files)] { read_files(files); });
    }
    void start_stream(int fd, std::string head)
    {
        m_reader = std::thread([this, fd, head = std::move(head)] { read_stream(fd, head); });
    }
    bool take(ReadItem& it) { return m_rslot.take(it); }
    /// Whether another frame follows (not an error, nor the end).
    bool frame_follows()
    {
        return m_rslot.peek([](const ReadItem& it) { return it.error.empty(); });
    }
    void join_reader()
    {
        if (m_reader.joinable())
            m_reader.join();
    }

private:
    void stage(const std::string& what, double seconds)
    {
        if (tool.verbose())
            std::fprintf(stderr, "%s: %-28s %8.1f ms\n", tool.name().c_str(), what.c_str(),
                         1000.0 * seconds);
    }
    ReadOptions read_options() const
    {
        ReadOptions ro;
        ro.max_pixels = tool.max_pixels();
        ro.frame_copies = tool.frame_copies();
        return ro;
    }
    void give(ReadItem it)
    {
        if (!m_rslot.put(std::move(it)))
            m_stop = true;
    }
    void give_error(const std::string& label, const std::string& err)
    {
        ReadItem it;
        it.error_label = label;
        it.error = err;
        give(std::move(it));
    }

    void read_files(const std::vector<SequenceFile>& files)
    {
        int index = 0;
        for (const auto& in : files) {
            if (m_stop)
                break;
            ++index;
            const double t0 = now_seconds();
            ReadItem it;
            std::string err, warning;
            ReadOptions ro = read_options();
            ro.warning = &warning;
            if (!read_image(in.path, it.frame.image, err, ro)) {
                give_error(in.path, err + frame_place(index, files.size()));
                break;
            }
            if (!warning.empty())
                tool.warn(in.path + ": " + warning);
            stage("read " + in.path, now_seconds() - t0);
            it.frame.index = index;
            const bool tagged = it.frame.image.spec().find_attribute(kFrameAttr) != nullptr;
            it.frame.number = in.numbered ? in.number
                                          : it.frame.image.spec().get_int_attribute(kFrameAttr, index);
            it.frame.numbered = in.numbered || tagged || files.size() > 1;
            it.frame.label = in.path;
            give(std::move(it));
        }
        m_rslot.close();
    }

    void read_stream(int fd, const std::string& head)
    {
        FrameReader reader(fd, head, read_options());
        FrameBytes bytes;
        for (int index = 1; !m_stop; ++index) {
            const double t0 = now_seconds();
            std::string err;
            const int r = reader.next(bytes, err);
            if (r == 0) {
                if (index == 1)
                    give_error("-", "empty input (nothing on standard input)");
                break;
            }
            const std::string label = index == 1 ? "-" : format("- (frame {})", index);
            if (r < 0) {
                // The first frame of a stream is the input: its place goes without saying.
                const std::string first = "frame 1 (byte 0): ";
                give_error("-", err.compare(0, first.size(), first) == 0 ? err.substr(first.size()) : err);
                break;
            }
            ReadItem it;
            if (!read_image_from_memory(bytes.bytes, it.frame.image, err, read_options())) {
                give_error("-", index == 1 ? err : format("frame {} (byte {}): {}", index, bytes.offset, err));
                break;
            }
            bytes.bytes.clear();
            stage("read " + label, now_seconds() - t0);
            it.frame.index = index;
            it.frame.number = it.frame.image.spec().get_int_attribute(kFrameAttr, index);
            it.frame.numbered = index > 1 || it.frame.image.spec().find_attribute(kFrameAttr);
            it.frame.label = label;
            give(std::move(it));
        }
        m_rslot.close();
    }

    void write_frames()
    {
        Frame f;
        while (m_wslot.take(f)) {
            if (f.numbered)
                f.image.specmod().attribute(kFrameAttr, f.number);
            else
                f.image.specmod().erase_attribute(kFrameAttr);
            std::string fmt = f.wopt.format.empty()
                                  ? (f.output == "-" ? "exr" : format_from_extension(f.output))
                                  : f.wopt.format;
            ImageBuf kept;  // a display format: colour and alpha only
            if (tool.fit_channels(f.image, kept, fmt, f.wopt, f.output))
                f.image = std::move(kept);
            tool.describe("output " + f.output, f.image);
            const double t0 = now_seconds();  // -v's write time: the encoding
            std::string err;
            if (!tool.fit_half(f.image, f.wopt, f.label, err)) {
                m_werror = f.label + ": " + err;
                m_wfailed = true;
                m_wslot.cancel();
                return;
            }
            if (!write_image(f.image, f.output, f.wopt, err)) {
                m_werror = f.output + ": " + err;
                m_wfailed = true;
                m_wslot.cancel();
                return;
            }
            stage("write " + f.output, now_seconds() - t0);
            f.image.clear();
            progress.frame_done(f.index);
        }
    }

    Slot<ReadItem> m_rslot;
    Slot<Frame> m_wslot;
    std::thread m_reader, m_writer;
    std::atomic<bool> m_stop{false}, m_wfailed{false};
    std::string m_werror;
};

std::string frame_place(size_t index, size_t total)
{
    return total > 1 ? format(" (frame {} of {})", index, total) : std::string();
}

void loop_warn(FrameLoop* loop, const std::string& line)
{
    loop->progress.say(line);
}

void loop_exit(FrameLoop* loop, const std::string& message, int code)
{
    // Every frame before this one is written whole (the writer finishes
    // what it was given); the reader may be blocked on its input, so the
    // process ends without running destructors.
    if (!loop->write_failed())
        loop->drain();
    remove_pending_temporary();  // what the run kept (the writer's own are gone)
    loop->progress.end();
    std::fprintf(stderr, "%s\n", message.c_str());
    std::fflush(stdout);
    std::_Exit(code);
}

// ---- Tool's side

Tool::~Tool() { delete m_own_loop; }

namespace {

std::string several_frames(const std::string& output, int n = 0)
{
    return Strutil::fmt::format("{} to one file '{}': give -o a frame pattern (out.#.exr) or - "
                                "(several frames, one stream)",
                                n ? Strutil::fmt::format("{} frames", n) : "several frames", output);
}

}  // namespace

void Tool::check_sequence_outputs(const std::vector<SequenceFile>& files) const
{
    if (!output_is_pattern())
        return;
    // Each frame's number as the frame loop will give it: its name's, else
    // its place (a frame's own hdrfilm:Frame, read with its pixels, can
    // still differ: the loop refuses a number twice then).
    std::map<int, size_t> first_of;
    std::map<std::pair<dev_t, ino_t>, size_t> input_at;  // an input file, by identity
    for (size_t j = 0; j < files.size(); ++j) {
        struct stat st {};
        if (::stat(files[j].path.c_str(), &st) == 0)
            input_at.emplace(std::make_pair(st.st_dev, st.st_ino), j);
    }
    auto of = [&](size_t i) { return frame_place(i + 1, files.size()); };
    for (size_t k = 0; k < files.size(); ++k) {
        const int number = files[k].numbered ? files[k].number : int(k) + 1;
        const std::string out = frame_name(m_output, number);
        if (auto [at, fresh] = first_of.emplace(number, k); !fresh)
            fail(files[k].path, Strutil::fmt::format(
                                    "frame number {} again{}: its output {} is also that of {} "
                                    "(number the frames, or write a stream with -o -)",
                                    number, of(k), out, files[at->second].path));
        struct stat st {};
        if (::stat(out.c_str(), &st) != 0)
            continue;
        if (S_ISDIR(st.st_mode))
            fail(out, Strutil::fmt::format("is a folder, not a file to write{}", of(k)));
        // Written over an input not yet read, that input would be this run's
        // own output by its turn.
        auto in = input_at.find(std::make_pair(st.st_dev, st.st_ino));
        if (in != input_at.end() && in->second > k)
            fail(out, Strutil::fmt::format("the output of frame {} is input frame {} of {}, which it "
                                           "would overwrite before it is read",
                                           k + 1, in->second + 1, files.size()));
    }
}

void Tool::claim_output(std::set<std::string>& outputs, const std::string& label, int number) const
{
    if (output_is_pattern() && !outputs.insert(output_for(number)).second)
        fail(label, Strutil::fmt::format("frame number {} again: {} is written already "
                                         "(number the frames, or write a stream with -o -)",
                                         number, output_for(number)));
}

std::string Tool::several_frames_refused(const WriteOptions& opt, int n) const
{
    if (output_is_pattern())
        return "";
    if (m_output != "-")
        return several_frames(m_output, n);
    // A stream carries several frames where each frame's end is in its own
    // header (EXR, PFM: framestream.h); a reader takes any other format on
    // standard input as one frame, to the end, and would lose the rest.
    std::string fmt = write_options(opt, "-").format;
    if (fmt.empty())
        fmt = "exr";
    if (fmt == "exr" || fmt == "pfm")
        return "";
    return Strutil::fmt::format("{} to standard output as {}: a stream of several frames is EXR or "
                                "PFM (a reader takes any other format as one frame); give -o a "
                                "frame pattern (out.#.{}) or --format exr",
                                n ? Strutil::fmt::format("{} frames", n) : "several frames", fmt, fmt);
}

bool Tool::output_is_pattern() const { return m_output != "-" && has_frame_pattern(m_output); }

std::string Tool::output_for(int number) const
{
    return output_is_pattern() ? frame_name(m_output, number) : m_output;
}

void Tool::set_output(Frame& f, const WriteOptions& opt) const
{
    f.output = output_for(f.number);
    f.numbered |= output_is_pattern();  // a numbered file carries its number
    f.wopt = write_options(opt, f.output);  // -d, --compression, --quality, --format
}


void Tool::own_loop()
{
    if (m_loop)
        return;
    m_own_loop = new FrameLoop(*this);
    m_loop = m_own_loop;
    m_loop->progress.init(m_name, m_progress, !m_no_progress && !m_verbose, 0);
}

void Tool::emit(Frame f, const WriteOptions& opt)
{
    own_loop();
    set_output(f, opt);
    if (f.label.empty())
        f.label = m_input;
    m_loop->emit(std::move(f));
}

void Tool::finish()
{
    if (!m_own_loop)
        return;
    m_loop->drain();
    if (m_loop->write_failed())
        m_loop->fail_written();
    m_loop->progress.end();
    m_loop = nullptr;
    delete m_own_loop;
    m_own_loop = nullptr;
}

int Tool::run_made(const FrameFn& make, const std::function<bool()>& next,
                   const WriteOptions& opt)
{
    const bool one_file = !several_frames_refused(opt).empty();
    own_loop();  // the progress line's clock starts with the first frame's making
    int n = 0;
    std::set<std::string> outputs;  // a pattern's files written so far
    for (bool more = true; more; ++n) {
        Frame f;
        f.index = n + 1;
        make(f);
        claim_output(outputs, f.label.empty() ? m_input : f.label, f.number);
        if (!one_file)  // written now, while the source may still be making the next
            emit(std::move(f), opt);
        more = next();
        if (more && one_file)  // refused before anything is written
            usage_error(several_frames_refused(opt));
        if (one_file)
            emit(std::move(f), opt);
    }
    finish();
    return n;
}

bool Tool::sample_input(SniffedInput& in)
{
    if (m_inputs.size() > 1 || has_frame_pattern(m_input))
        return false;
    std::string err;
    if (!sniff_input(m_input, in, err))
        fail(m_input, err);
    if (in.samples)
        return true;
    if (m_input == "-")
        m_head = std::move(in.head);  // run() reads the stream on from there
    in.close();
    return false;
}

int Tool::run(const FrameFn& fn, const WriteOptions& opt)
{
    return run(fn, opt, 0, std::move(m_head));
}

int Tool::run(const FrameFn& fn, const WriteOptions& opt, int fd, std::string head)
{
    FrameLoop loop(*this);
    const bool stream = m_inputs.size() == 1 && m_inputs[0] == "-";
    int total = 0;  // a sequence's frames (0: a stream, whose number is not known)
    std::vector<SequenceFile> files;
    if (stream) {
        if (head.empty() && isatty(fd))
            fail("-", "no input: standard input is a terminal "
                      "(give a file name, or pipe an image in)");
    } else {
        // The sequence, every frame checked before anything is written.
        std::string bad, err;
        if (!expand_names(m_inputs, m_frames, files, bad, err))
            fail(bad, err);
        for (size_t i = 0; i < files.size(); ++i) {
            // Whether it opens, and what its header says, for every frame
            // (its pixels are read when its turn comes: a frame found
            // damaged then ends the run as in a stream).
            std::string err, fmt;
            if (!check_image_file(files[i].path, fmt, err))
                fail(files[i].path, err + frame_place(i + 1, files.size()));
        }
        total = int(files.size());
        if (total > 1 && !several_frames_refused(opt).empty())
            usage_error(several_frames_refused(opt, total));
        check_sequence_outputs(files);
    }
    write_options(opt, m_output);  // a usage error before anything is read
    loop.progress.init(m_name, m_progress, !m_no_progress && !m_verbose, total);
    m_loop = &loop;
    if (stream)
        loop.start_stream(fd, std::move(head));
    else
        loop.start_files(std::move(files));

    int n = 0;
    ReadItem it;
    std::set<std::string> outputs;
    const bool single_file_out = !several_frames_refused(opt).empty();  // one frame at most
    while (loop.take(it)) {
        if (!it.error.empty())
            fail(it.error_label, it.error);
        Frame f = std::move(it.frame);
        m_last_mark = m_timer();
        // (A stream's frame is named in its label: "- (frame 2)".)
        f.image = finish_input(std::move(f.image), f.label, frame_place(f.index, total));
        set_output(f, opt);
        claim_output(outputs, f.label, f.number);
        // Several frames of a stream to one file: refused before the first
        // is written.
        if (stream && single_file_out && f.index == 1 && loop.frame_follows())
            usage_error(several_frames_refused(opt));
        // The tool sees the frame in working order (channels.h): colour
        // first, then alpha, then data; the output has the input's order.
        ChannelRoles roles;
        std::string err;
        if (!channel_roles(f.image.spec(), m_layer, roles, err))
            fail(f.label, err);
        describe_roles(f.image.spec(), roles);
        const ImageSpec original = f.image.spec();
        to_working(f.image, roles);
        fn(f);
        if (f.write) {
            from_working(f.image, original, roles);
            loop.emit(std::move(f));
        }
        ++n;
    }
    loop.join_reader();
    loop.drain();
    if (loop.write_failed())
        loop.fail_written();
    loop.progress.end();
    m_loop = nullptr;
    return n;
}

}  // namespace hdrfilm
