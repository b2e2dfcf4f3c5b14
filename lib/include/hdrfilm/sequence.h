// Frame sequences ("shots"): numbered file names and --frames lists, in
// oiiotool's conventions (OIIO's "Frame sequences" documentation and its
// Filesystem::enumerate_sequence / parse_pattern).
//
// Frame patterns -- one per name, in the file name:
// - '#' stands for 4 digits and '@' for one; a run of them adds up, so
//   "@@@" is 3 digits and "#@@" is 6 (oiiotool: "#@@ means 6 digits").
// - printf's "%0Nd" (N digits) and "%d" (no padding).  "%Nd" without the
//   zero pads with spaces in printf and is refused; any other '%' is an
//   ordinary character.
// - A frame number is written as printf's "%0Nd" writes it, which is what
//   oiiotool does: zero-padded to N characters, more digits when the number
//   needs them ("f.#.exr", 12345 -> "f.12345.exr"), and a negative number
//   with its sign counted in the width ("f.#.exr", -7 -> "f.-007.exr").
// - Only one pattern per name: a second one is an error for
//   parse_frame_pattern(), existing_frames() and frame_of(); frame_name()
//   replaces the first and leaves the rest, as oiiotool does.
// - As in oiiotool, every '#' and '@' in a name is a pattern character
//   ("icon@2x.png" is a pattern); a tool takes a name with none as one file.
// - oiiotool's range-in-pattern form ("f.1-10#.exr") is not supported: the
//   frames are given apart, with parse_frames().
//
// --frames lists (parse_frames), as oiiotool's: comma-separated items,
// each one of
//   N          one frame
//   A-B        A to B inclusive, forwards or backwards ("5-1" = 5 4 3 2 1)
//   A-BxS      every S-th frame from A ("1-10x3" = 1 4 7 10)
//   A-ByS      the complement: the frames of A-B that A-BxS skips
//              ("1-5y2" = 2 4)
// Numbers may be negative ("-10--2", "1--2" = 1 0 -1 -2).  A negative step
// counts down from the larger end ("1-10x-3" = 10 7 4 1), as oiiotool's.
// Frames come in the order given, repeats kept.  Stricter than oiiotool,
// which ignores what it cannot parse: spaces, empty items, a missing
// number, trailing text, a step of 0 (oiiotool quietly takes 1), numbers
// outside int, a list selecting no frame, and more than kMaxFrames frames
// are errors.
//
// Matching files on disk (existing_frames, frame_of): a name matches when
// it is exactly the name frame_name() gives some frame number.  oiiotool
// matches "at least N digits"; requiring the canonical spelling as well
// means the same frame can never match twice ("f.0012.exr" is frame 12 for
// "f.#.exr"; "f.12.exr" and "f.00012.exr" are not frames of it) and every
// matched name round-trips through frame_name().  Negative frames written
// by frame_name() are found too.  A name spelled so for a number outside
// int ("f.99999999999.exr") is no frame, and existing_frames() refuses it
// rather than skip a file of the shot unsaid.
//
// Errors: false and a one-line `err` that does not repeat the name.
#pragma once

#include <string>
#include <vector>

namespace hdrfilm {

/// At most this many frames in one --frames list.
inline constexpr int kMaxFrames = 1000000;

/// A name split at its frame pattern.
struct FramePattern {
    std::string prefix;  ///< before the pattern
    std::string suffix;  ///< after the pattern
    int digits = 0;      ///< the padding: minimum characters (0 = none)
};

/// True if `name` holds a frame pattern: '#' (4-digit padded frame number),
/// '@' (one digit each, so '@@@' = 3 digits padded), or printf-style '%0Nd'
/// / '%d' (or the refused '%Nd').
bool has_frame_pattern(const std::string& name);

/// Splits `name` at its one frame pattern; false with `err` if it has none,
/// more than one, "%Nd" (space padding) or a padding over 20 digits.
bool parse_frame_pattern(const std::string& name, FramePattern& p, std::string& err);

/// The name of frame `frame`: "out.#.png", 7 -> "out.0007.png";
/// "f.%03d.exr", 12 -> "f.012.exr"; "f.@.exr", 123 -> "f.123.exr";
/// "f.#.exr", -7 -> "f.-007.exr" (printf's %04d).  Only the first pattern
/// is replaced; a name with none is returned unchanged.
std::string frame_name(const std::string& pattern, int frame);

/// The name of frame `frame` for a parsed pattern.
std::string frame_name(const FramePattern& pattern, int frame);

/// Parses a --frames list ("1001-1100", "1-100x2", "1,5,9-12", "7", "10-1")
/// into frame numbers in the order given; false and a one-line `err` on
/// anything malformed (see the top of this file).
bool parse_frames(const std::string& spec, std::vector<int>& frames, std::string& err);

/// The frame numbers of the existing files (regular files, or links to
/// them) whose names match `pattern` in its folder (see the top of this
/// file), sorted ascending; none is not an error.  False and `err` if the
/// pattern is bad, its pattern lies in a folder name, the folder cannot
/// be read, or a file's name is the pattern's spelling of a number beyond
/// int (then `*bad_file`, if given, is the first such file by name, with
/// the pattern's folder).
bool existing_frames(const std::string& pattern, std::vector<int>& frames, std::string& err,
                     std::string* bad_file = nullptr);

/// A named file of a sequence: its path and frame number, if its name
/// gives one (`numbered`).
struct SequenceFile {
    std::string path;
    int number = 0;
    bool numbered = false;
};

/// The frame number a file's name ends in: the digits (at most 9) that end
/// its name before the extension, as in f.1001.exr or shot_0007.tif; false
/// if there are none (a.exr, v2_final.exr).
bool number_in_name(const std::string& path, int& number);

/// `names` as files: a name without a pattern as itself, one with a pattern
/// as its frames `frames` (or, if empty, the existing files that match),
/// numbered by them.  Several names without a pattern are a sequence too:
/// numbered by the numbers their names end in, if each has one and no two
/// are the same (f.1001.exr f.1002.exr are 1001, 1002), else not numbered
/// (a.exr b.exr: the reader numbers them by their place, or the frame's
/// own hdrfilm:Frame).  False with `bad` the name and `err` the reason when
/// a pattern matches no file or cannot be read; `bad` is the file when one
/// matches it with a number beyond int (existing_frames()).
bool expand_names(const std::vector<std::string>& names, const std::vector<int>& frames,
                  std::vector<SequenceFile>& files, std::string& bad, std::string& err);

/// The frame number `path` holds for `pattern`: true when `path` is exactly
/// frame_name(pattern, frame) for some frame (both compared whole, folders
/// included).
bool frame_of(const std::string& pattern, const std::string& path, int& frame);

}  // namespace hdrfilm
