// Checks made on an input before a Debian library's decoder sees it, where
// the decoder would otherwise succeed on a broken file or say more than one
// line about it (docs/reliability.md lists each case).
#pragma once

#include <OpenImageIO/filesystem.h>

#include <string>

namespace hdrfilm {

/// TIFF: the first image's strips (or tiles) lie inside the file.  OIIO
/// 2.4's TIFF reader returns black pixels and no error for a file cut short
/// inside its pixel data; this refuses it ("truncated TIFF file ...").
/// Structures it cannot follow are left to the decoder (true).
bool check_tiff_extent(OIIO::Filesystem::IOProxy& in, std::string& err);

/// PNG: every chunk up to IEND lies inside the file.  OIIO 2.4's PNG
/// reader, on a read past the end, leaves libpng's longjmp to skip its own
/// destructors (a leak) after libpng printed a line of its own; this
/// refuses the file first ("truncated PNG file ...").
bool check_png_extent(OIIO::Filesystem::IOProxy& in, std::string& err);

/// A DPX file whose header claims user data or an image offset beyond the
/// file is refused before OIIO's reader allocates them.
bool check_dpx_extent(OIIO::Filesystem::IOProxy& in, std::string& err);

/// OpenEXR: the header's attributes, every part's chunk offset table and
/// every chunk (its leader and its data) lie inside the input; a corrupt
/// one is refused ("damaged OpenEXR offset table ...", "truncated OpenEXR
/// file ...").  OIIO 2.4.7's OpenEXR reader gives OpenEXRCore the proxy's
/// position (0), not its size, as the file's size, so none of the core
/// library's checks against the file size apply: an offset of 2^64 - 1 in
/// the table becomes a read at -1, which IOMemReader::pread does not bound
/// (a heap overflow), and an attribute claiming 1.7 GB is allocated before
/// the read fails.  Multi-part and deep files are walked too.
bool check_exr_extent(OIIO::Filesystem::IOProxy& in, std::string& err);

/// The check above for `format` (detect_format()'s name: "tiff", "png", "dpx",
/// "openexr"); true for the others.
bool check_extent(const std::string& format, OIIO::Filesystem::IOProxy& in, std::string& err);

/// While alive, whatever is written on stderr (fd 2) goes to a memory file;
/// on destruction stderr is restored and what was written meanwhile is
/// passed on, except libpng's own "libpng error: ..." / "libpng warning:"
/// lines: OIIO 2.4's PNG reader installs no libpng error handler, so libpng
/// prints the message that OIIO then reports again.  Inactive when `on` is
/// false or a memory file cannot be made.
class LibpngStderr {
public:
    explicit LibpngStderr(bool on);
    ~LibpngStderr();
    LibpngStderr(const LibpngStderr&) = delete;
    LibpngStderr& operator=(const LibpngStderr&) = delete;

private:
    int m_saved = -1, m_mem = -1;
};

}  // namespace hdrfilm
