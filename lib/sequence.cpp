// Frame sequences: patterns and --frames lists.  See sequence.h.
#include "hdrfilm/sequence.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <limits>
#include <set>
#include <sys/stat.h>

namespace hdrfilm {

namespace {

constexpr int kMaxDigits = 20;

struct Token {
    size_t begin = 0, end = 0;  // [begin, end) in the name
    int digits = 0;
    bool space_padded = false;  // "%Nd"
};

// The frame-pattern tokens of `name`, left to right.
std::vector<Token> tokens(const std::string& name)
{
    std::vector<Token> out;
    for (size_t i = 0; i < name.size();) {
        const char c = name[i];
        if (c == '#' || c == '@') {
            Token t;
            t.begin = i;
            while (i < name.size() && (name[i] == '#' || name[i] == '@'))
                t.digits += name[i++] == '#' ? 4 : 1;
            t.end = i;
            out.push_back(t);
        } else if (c == '%') {
            size_t j = i + 1;
            while (j < name.size() && name[j] >= '0' && name[j] <= '9')
                ++j;
            if (j < name.size() && name[j] == 'd') {
                Token t;
                t.begin = i;
                t.end = j + 1;
                const std::string width = name.substr(i + 1, j - i - 1);
                t.space_padded = !width.empty() && width[0] != '0';
                for (char w : width)  // saturating: over kMaxDigits is refused
                    t.digits = std::min(t.digits * 10 + (w - '0'), 9999);
                out.push_back(t);
                i = j + 1;
            } else {
                ++i;
            }
        } else {
            ++i;
        }
    }
    return out;
}

std::string number(int frame, int digits)
{
    char buf[64];
    snprintf(buf, sizeof(buf), "%0*d", std::min(digits, kMaxDigits), frame);
    return buf;
}

// An int from "-?[0-9]+", nothing else; false on overflow.
bool parse_int(const std::string& s, int& v)
{
    size_t i = 0;
    const bool neg = !s.empty() && s[0] == '-';
    if (neg)
        ++i;
    if (i == s.size())
        return false;
    int64_t x = 0;
    for (; i < s.size(); ++i) {
        if (s[i] < '0' || s[i] > '9')
            return false;
        x = x * 10 + (s[i] - '0');
        if (x > int64_t(std::numeric_limits<int>::max()) + 1)
            return false;
    }
    if (neg)
        x = -x;
    if (x < std::numeric_limits<int>::min() || x > std::numeric_limits<int>::max())
        return false;
    v = int(x);
    return true;
}

// Whether `mid` is printf's "%0*d" spelling (`digits` wide, the sign
// counted) of a whole number of any size, as number() would write it if an
// int could hold it.
bool canonical_number(const std::string& mid, int digits)
{
    const bool neg = !mid.empty() && mid[0] == '-';
    const std::string d = mid.substr(neg ? 1 : 0);
    if (d.empty() || d.find_first_not_of("0123456789") != std::string::npos)
        return false;
    const std::string core = d.substr(std::min(d.find_first_not_of('0'), d.size() - 1));
    if (neg && core == "0")
        return false;
    const size_t width = core.size() + (neg ? 1 : 0);
    const size_t pad = size_t(digits) > width ? size_t(digits) - width : 0;
    return mid == (neg ? "-" : "") + std::string(pad, '0') + core;
}

// What a name is to a pattern: none of its names, frame `frame`, or the
// name of a number beyond int (f.99999999999.exr), which no frame can be:
// existing_frames() refuses it, where skipping it lost the file unsaid.
enum class Match { None, Frame, BeyondInt };

Match match(const FramePattern& p, const std::string& name, int& frame)
{
    if (name.size() <= p.prefix.size() + p.suffix.size()
        || name.compare(0, p.prefix.size(), p.prefix) != 0
        || name.compare(name.size() - p.suffix.size(), p.suffix.size(), p.suffix) != 0)
        return Match::None;
    const std::string mid
        = name.substr(p.prefix.size(), name.size() - p.prefix.size() - p.suffix.size());
    int n;
    if (!parse_int(mid, n))
        return canonical_number(mid, p.digits) ? Match::BeyondInt : Match::None;
    if (number(n, p.digits) != mid)
        return Match::None;
    frame = n;
    return Match::Frame;
}

}  // namespace

bool has_frame_pattern(const std::string& name)
{
    return !tokens(name).empty();
}

bool parse_frame_pattern(const std::string& name, FramePattern& p, std::string& err)
{
    const std::vector<Token> t = tokens(name);
    if (t.empty()) {
        err = "no frame pattern ('#', '@', '%0Nd' or '%d') in the name";
        return false;
    }
    if (t.size() > 1) {
        err = "more than one frame pattern ('" + name.substr(t[0].begin, t[0].end - t[0].begin)
              + "' and '" + name.substr(t[1].begin, t[1].end - t[1].begin) + "')";
        return false;
    }
    const std::string text = name.substr(t[0].begin, t[0].end - t[0].begin);
    if (t[0].space_padded) {
        err = "'" + text + "' pads with spaces: use '%0" + text.substr(1) + "'";
        return false;
    }
    if (t[0].digits > kMaxDigits) {
        err = "frame pattern '" + text + "' pads to more than " + std::to_string(kMaxDigits)
              + " digits";
        return false;
    }
    p.prefix = name.substr(0, t[0].begin);
    p.suffix = name.substr(t[0].end);
    p.digits = t[0].digits;
    return true;
}

std::string frame_name(const FramePattern& p, int frame)
{
    return p.prefix + number(frame, p.digits) + p.suffix;
}

std::string frame_name(const std::string& pattern, int frame)
{
    const std::vector<Token> t = tokens(pattern);
    if (t.empty())
        return pattern;
    return pattern.substr(0, t[0].begin) + number(frame, t[0].digits)
           + pattern.substr(t[0].end);
}

bool parse_frames(const std::string& spec, std::vector<int>& frames, std::string& err)
{
    frames.clear();
    if (spec.empty()) {
        err = "empty frame list";
        return false;
    }
    // The messages below quote the list: a control character (a newline)
    // in it would break the one-line error.
    for (unsigned char c : spec)
        if (c < 0x20 || c == 0x7f) {
            err = "control character in the frame list";
            return false;
        }
    struct Range {
        int first, last, step;
        bool complement;
    };
    std::vector<Range> ranges;
    int64_t total = 0;
    size_t start = 0;
    for (;;) {
        const size_t comma = spec.find(',', start);
        const std::string item
            = spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (item.empty()) {
            err = "empty item in frame list '" + spec + "' (a comma too many?)";
            return false;
        }
        auto bad = [&](const std::string& why) {
            err = "bad frame range '" + item + "': " + why;
            return false;
        };
        // START, START-END, START-ENDxSTEP, START-ENDySTEP; START and END may
        // be negative, so the range's '-' is the first one after a digit.
        size_t dash = std::string::npos;
        for (size_t i = 1; i < item.size(); ++i)
            if (item[i] == '-' && item[i - 1] >= '0' && item[i - 1] <= '9') {
                dash = i;
                break;
            }
        const std::string a = item.substr(0, dash);
        std::string b, s;
        bool complement = false;
        if (dash != std::string::npos) {
            b = item.substr(dash + 1);
            const size_t x = b.find_first_of("xy");
            if (x != std::string::npos) {
                complement = b[x] == 'y';
                s = b.substr(x + 1);
                b = b.substr(0, x);
                if (s.empty())
                    return bad(std::string("no step after '") + (complement ? 'y' : 'x') + "'");
            }
            if (b.empty())
                return bad("no end after '-'");
        }
        const std::string form = "expected N, A-B, A-BxSTEP or A-BySTEP";
        auto parse = [&](const std::string& text, int& v) {
            if (parse_int(text, v))
                return true;
            const bool digits_only = !text.empty()
                && text.find_first_not_of("0123456789", text[0] == '-' ? 1 : 0)
                       == std::string::npos && text != "-";
            return digits_only ? bad("'" + text + "' is out of range")
                               : bad("'" + text + "' is not a number (" + form + ")");
        };
        Range r{0, 0, 1, complement};
        if (!parse(a, r.first))
            return false;
        r.last = r.first;
        if (dash != std::string::npos && !parse(b, r.last))
            return false;
        if (!s.empty() && !parse(s, r.step))
            return false;
        if (r.step == 0)
            return bad("the step is 0");
        // oiiotool's direction rules.
        if (r.step < 0 && r.first < r.last)
            std::swap(r.first, r.last);
        if (r.first > r.last && r.step > 0)
            r.step = -r.step;
        const int64_t n = std::abs(int64_t(r.last) - r.first) + 1;
        const int64_t every = std::abs(int64_t(r.step));
        const int64_t picked = (n - 1) / every + 1;
        total += complement ? n - picked : picked;
        if (total > kMaxFrames) {
            err = "frame list '" + spec + "' has more than " + std::to_string(kMaxFrames)
                  + " frames";
            return false;
        }
        ranges.push_back(r);
        if (comma == std::string::npos)
            break;
        start = comma + 1;
    }
    if (total == 0) {
        err = "frame list '" + spec + "' selects no frames";
        return false;
    }
    frames.reserve(size_t(total));
    for (const Range& r : ranges) {
        // By the step; a complement ("y") one by one, which picks at least
        // half of its range (none when the step is 1), so every loop stays
        // within 2 kMaxFrames turns ("21-1952991100x3302" walked 2e9 before).
        const int64_t dir = r.step > 0 ? 1 : -1, every = std::abs(int64_t(r.step));
        const int64_t n = std::abs(int64_t(r.last) - r.first) + 1;
        if (!r.complement)
            for (int64_t k = 0; k < n; k += every)
                frames.push_back(int(r.first + dir * k));
        else if (every > 1)
            for (int64_t k = 0; k < n; ++k)
                if (k % every != 0)
                    frames.push_back(int(r.first + dir * k));
    }
    return true;
}

bool frame_of(const std::string& pattern, const std::string& path, int& frame)
{
    FramePattern p;
    std::string err;
    return parse_frame_pattern(pattern, p, err) && match(p, path, frame) == Match::Frame;
}

bool existing_frames(const std::string& pattern, std::vector<int>& frames, std::string& err,
                     std::string* bad_file)
{
    frames.clear();
    FramePattern p;
    if (!parse_frame_pattern(pattern, p, err))
        return false;
    const size_t folder = p.prefix.rfind('/') + 1;  // 0 without one
    const std::string shown = p.prefix.substr(0, folder);  // a file as the pattern names it
    if (p.suffix.find('/') != std::string::npos) {
        err = "the frame pattern is in a folder name (only file names are numbered)";
        return false;
    }
    const size_t slash = p.prefix.rfind('/');
    std::string dir = ".";
    if (slash != std::string::npos) {
        dir = p.prefix.substr(0, slash);
        if (dir.empty())
            dir = "/";
        p.prefix = p.prefix.substr(slash + 1);
    }
    DIR* d = opendir(dir.c_str());
    if (!d) {
        err = errno == ENOENT    ? "no such folder"
              : errno == ENOTDIR ? "not a folder: '" + dir + "'"
                                 : "cannot read the folder: " + std::string(strerror(errno));
        return false;
    }
    std::string beyond;  // the first, by name, of the files numbered beyond int
    errno = 0;
    while (const dirent* e = readdir(d)) {
        int n;
        const Match m = match(p, e->d_name, n);
        if (m == Match::None)
            continue;
        struct stat st;
        const std::string path = dir + "/" + e->d_name;
        if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
            if (m == Match::Frame)
                frames.push_back(n);
            else if (beyond.empty() || e->d_name < beyond)
                beyond = e->d_name;
        }
        errno = 0;
    }
    const int read_errno = errno;
    closedir(d);
    if (read_errno != 0) {
        err = "cannot read the folder: " + std::string(strerror(read_errno));
        frames.clear();
        return false;
    }
    if (!beyond.empty()) {
        const std::string digits = beyond.substr(
            p.prefix.size(), beyond.size() - p.prefix.size() - p.suffix.size());
        err = "frame number " + digits + " is out of range ("
              + std::to_string(std::numeric_limits<int>::min()) + " to "
              + std::to_string(std::numeric_limits<int>::max()) + ") for the pattern '"
              + pattern + "'";
        if (bad_file)
            *bad_file = shown + beyond;
        frames.clear();
        return false;
    }
    std::sort(frames.begin(), frames.end());
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    return true;
}

bool number_in_name(const std::string& path, int& number)
{
    const size_t slash = path.find_last_of('/');
    const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
    const size_t dot = base.find_last_of('.');
    const std::string stem = dot == std::string::npos || dot == 0 ? base : base.substr(0, dot);
    size_t k = stem.size();
    while (k > 0 && std::isdigit(static_cast<unsigned char>(stem[k - 1])))
        --k;
    const size_t digits = stem.size() - k;
    if (digits == 0 || digits > 9)
        return false;
    number = std::stoi(stem.substr(k));
    return true;
}

bool expand_names(const std::vector<std::string>& names, const std::vector<int>& frames,
                  std::vector<SequenceFile>& files, std::string& bad, std::string& err)
{
    files.clear();
    std::vector<size_t> plain;  // the files named without a pattern
    for (const auto& name : names) {
        if (!has_frame_pattern(name)) {
            plain.push_back(files.size());
            files.push_back({name, 0, false});
            continue;
        }
        std::vector<int> numbers = frames;
        bad = name;
        // Checked with --frames's numbers too: frame_name() fills in the
        // first marker only, and would leave a second one as text.
        if (FramePattern p; !parse_frame_pattern(name, p, err))
            return false;
        if (numbers.empty()) {
            if (!existing_frames(name, numbers, err, &bad))
                return false;
            if (numbers.empty()) {
                err = "no file matches the frame pattern";
                return false;
            }
        }
        for (int n : numbers)
            files.push_back({frame_name(name, n), n, true});
    }
    // Several plain names: numbered by their names if every one gives a
    // number of its own.
    if (plain.size() > 1) {
        std::set<int> seen;
        std::vector<int> numbers;
        for (size_t i : plain) {
            int n;
            if (!number_in_name(files[i].path, n) || !seen.insert(n).second)
                break;
            numbers.push_back(n);
        }
        if (numbers.size() == plain.size())
            for (size_t k = 0; k < plain.size(); ++k)
                files[plain[k]].number = numbers[k], files[plain[k]].numbered = true;
    }
    bad.clear();
    return true;
}

}  // namespace hdrfilm
