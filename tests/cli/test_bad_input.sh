#!/usr/bin/env bash
# The bad-input matrix (docs/reliability.md): every tool against every kind
# of bad input a pipeline meets.  Each must end with exit 1 (2 for usage)
# and one line on stderr naming the tool, write no partial file, and leave
# an existing output byte-identical.  Prints
#   "N bad inputs tried, C crashes, P partial files"
# and fails on any crash, partial file or wrong answer.
#   tests/cli/test_bad_input.sh BINDIR SOURCEDIR
set -u
BIN=$1
SRC=$2
T=$(mktemp -d /tmp/hdrfilm-bad-XXXXXX)
trap 'umount "$T/full" 2>/dev/null; chmod -R u+w "$T" 2>/dev/null; rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO
tools="hdrfilter hdrbloom hdrtonemap hdrgamma hdrdither"
ext() { [ "$1" = hdrdither ] && echo png || echo exr; }

tried=0 crashes=0 partial=0 wrong=0
O=$T/out    # each attempt's output folder, emptied between attempts
mkdir -p "$O"

# judge TOOL WHAT WANT RC ERRFILE OUT HAD: the verdict on one attempt.
# WANT: the exit code wanted (1 or 2), or "sig:N" (killed by signal N, or
# exit 1).  HAD: OUT held $T/ref before.
judge() {
    local tool=$1 what=$2 want=$3 rc=$4 errf=$5 out=$6 had=$7 pat=${8:-}
    local lines; lines=$(grep -c . "$errf")
    tried=$((tried + 1))
    # A crash: a signal we did not send, a sanitizer's exit (86), a timeout.
    if [ "$rc" -ge 124 ] && [ "$want" != "sig:$((rc - 128))" ] || [ "$rc" -eq 86 ]; then
        crashes=$((crashes + 1))
        echo "CRASH (exit $rc): $tool, $what: $(head -c 600 "$errf")" >&2
    elif [ "${want#sig:}" != "$want" ]; then
        if [ "$rc" -ne $((128 + ${want#sig:})) ] && { [ "$rc" -ne 1 ] || [ "$lines" -ne 1 ]; }; then
            wrong=$((wrong + 1)); echo "FAIL: $tool, $what: exit $rc, $lines lines: $(cat "$errf")" >&2
        fi
    elif [ "$rc" -ne "$want" ] || [ "$lines" -ne 1 ] || ! grep -q "^$tool: " "$errf" \
         || { [ -n "$pat" ] && ! grep -qE -- "$pat" "$errf"; }; then
        wrong=$((wrong + 1))
        echo "FAIL: $tool, $what: exit $rc (want $want${pat:+, /$pat/}), $lines stderr lines: $(head -c 600 "$errf")" >&2
    fi
    # No partial file: the output as it was, and no temporary left beside it.
    local dir; dir=$(dirname "$out")
    if [ "$out" = /dev/full ]; then
        :
    elif { [ "$had" = 1 ] && ! cmp -s "$out" "$T/ref"; } || { [ "$had" = 0 ] && [ -e "$out" ]; } \
       || { [ -d "$dir" ] && ls -A "$dir" | grep -q '^\.'; }; then
        partial=$((partial + 1))
        echo "PARTIAL: $tool, $what: $(ls -lA "$dir" | tail -n +2 | tr '\n' ';')" >&2
    fi
    [ -d "$O" ] && rm -rf "${O:?}"/* "$O"/.[!.]* 2>/dev/null
}

# attempt TOOL WHAT WANT OUT COMMAND [PATTERN]: runs COMMAND (bash, stdout
# to /dev/null unless it says otherwise); every second attempt finds an
# existing OUT that must survive.  PATTERN: what the error line must say.
attempt() {
    local tool=$1 what=$2 want=$3 out=$4 cmd=$5 pat=${6:-} had=0
    if [ $((tried % 2)) -eq 1 ] && [ -d "$(dirname "$out")" ] && [ "$out" != /dev/full ]; then
        printf 'precious output %d\n' "$tried" > "$T/ref"
        cp "$T/ref" "$out" 2>/dev/null && had=1
    fi
    timeout -s KILL 120 bash -c "$cmd" > /dev/null 2> "$T/err"
    judge "$tool" "$what" "$want" $? "$T/err" "$out" "$had" "$pat"
}

# --- the inputs -------------------------------------------------------------
oiiotool "$SRC/data/courtyard.exr" --resize 64x32 -d float -o "$T/in.exr"
oiiotool "$SRC/data/courtyard.exr" --resize 2048x1024 -d float -o "$T/big.exr"  # 1.8 MB as hdrdither's PNG
oiiotool "$T/in.exr" -o "$T/in.hdr"
oiiotool "$T/in.exr" --tile 16 16 -o "$T/in-tiled.exr"
oiiotool "$T/in.exr" -d float -o "$T/in.tif"
oiiotool "$T/in.exr" -d uint8 -o "$T/in.png"
hdrgamma --to lin_rec709 --format pfm "$T/in.exr" > "$T/in.pfm"
{ printf 'HDRSAMPLES 1\nresolution 16 8\nchannels R G B\nsamples 200\nend\n'
  awk 'BEGIN { srand(5); for (i = 0; i < 200; i++) printf "%.5f %.5f %.4f %.4f %.4f\n", rand() * 16, rand() * 8, rand(), rand(), rand() }'
} > "$T/in.samples"

python3 - "$T" <<'PY'
import random, struct, sys, zlib
t = sys.argv[1]
rnd = random.Random(13)
def w(name, data): open(f"{t}/{name}", "wb").write(data)
w("random.bin", bytes(rnd.randrange(256) for _ in range(4096)))
w("random.exr", b"\x76\x2f\x31\x01" + bytes(rnd.randrange(256) for _ in range(4096)))
w("random.pfm", b"PF\n" + bytes(rnd.randrange(256) for _ in range(4096)))
w("random.hdr", b"#?RADIANCE\n" + bytes(rnd.randrange(256) for _ in range(4096)))
w("random.samples", b"HDRSAMPLES 1\n" + bytes(rnd.randrange(256) for _ in range(4096)))
# Headers claiming 2^31 x 2^31 pixels (PNG: its largest, 2^31 - 1), and a
# few bytes of pixels.
pad = bytes(256)
w("huge.pfm", b"PF\n2147483648 2147483648\n-1.0\n" + pad)
w("huge.hdr", b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2147483648 +X 2147483648\n" + pad)
def attr(name, typ, data):
    return name.encode() + b"\0" + typ.encode() + b"\0" + struct.pack("<i", len(data)) + data
lo, hi = -(1 << 30), (1 << 30) - 1   # a window 2^31 wide and high
box = struct.pack("<4i", lo, lo, hi, hi)
exr = (b"\x76\x2f\x31\x01" + struct.pack("<I", 2)
       + attr("channels", "chlist", b"R\0" + struct.pack("<iB3xii", 2, 0, 1, 1) + b"\0")
       + attr("compression", "compression", b"\0")
       + attr("dataWindow", "box2i", box) + attr("displayWindow", "box2i", box)
       + attr("lineOrder", "lineOrder", b"\0")
       + attr("pixelAspectRatio", "float", struct.pack("<f", 1))
       + attr("screenWindowCenter", "v2f", struct.pack("<2f", 0, 0))
       + attr("screenWindowWidth", "float", struct.pack("<f", 1)) + b"\0")
w("huge.exr", exr + pad)
n = 1 << 31
entries = [(256, 4, n), (257, 4, n), (258, 3, 32), (259, 3, 1), (262, 3, 1), (273, 4, 8 + 2 + 10 * 12 + 4),
           (277, 3, 1), (278, 4, 1), (279, 4, 4 * n - 4), (339, 3, 3)]
ifd = struct.pack("<H", len(entries)) + b"".join(
    struct.pack("<HHI", tag, typ, 1) + (struct.pack("<HH", v, 0) if typ == 3 else struct.pack("<I", v & 0xffffffff))
    for tag, typ, v in entries) + struct.pack("<I", 0)
w("huge.tif", b"II*\0" + struct.pack("<I", 8) + ifd + pad)
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)
big = (1 << 31) - 1
w("huge.png", b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", big, big, 8, 2, 0, 0, 0))
   + chunk(b"IDAT", zlib.compress(bytes(4096))) + chunk(b"IEND", b""))
w("huge.samples", b"HDRSAMPLES 1\nresolution 2147483647 2147483647\nchannels R G B\nend\n0.5 0.5 1 1 1\n")
# EXRs whose offset table, chunks or header lie about the bytes present
# (docs/reliability.md: OIIO 2.4.7's reader does not bound them).  The
# header ends at the first empty attribute name; the offset table follows.
def header_end(d):
    p = 8
    while d[p] != 0:
        for _ in range(2):
            p = d.index(b"\0", p) + 1
        p += 4 + struct.unpack_from("<i", d, p)[0]
    return p + 1
def chunks(d, p, n):
    return [struct.unpack_from("<Q", d, p + 8 * i)[0] for i in range(n)]
for name in ("in", "in-tiled"):
    d = open(f"{t}/{name}.exr", "rb").read()
    p = header_end(d)
    n = (struct.unpack_from("<Q", d, p)[0] - p) // 8  # the first chunk follows the table
    offs = chunks(d, p, n)
    assert n >= 1 and min(offs) == p + 8 * n and max(offs) < len(d), (name, offs)
    leader = 8 if name == "in" else 20
    def put(at, fmt, v, src=d):
        b = bytearray(src); struct.pack_into(fmt, b, at, v); return bytes(b)
    w(f"{name}-offset-minus-one.exr", put(p + 8 * (n - 1), "<Q", (1 << 64) - 1))
    w(f"{name}-offset-past-end.exr", put(p + 8 * (n - 1), "<Q", len(d) + 4096))
    w(f"{name}-offset-in-table.exr", put(p, "<Q", p))
    w(f"{name}-chunk-size-past-end.exr", put(offs[-1] + leader - 4, "<i", len(d)))
    w(f"{name}-cut-in-table.exr", d[:p + 8 * n - 3])
# A 'Software' string attribute claiming 1.7 GB in a file of a few KB.
d = open(f"{t}/in.exr", "rb").read()
p = d.index(b"Software\0string\0") + len(b"Software\0string\0")
b = bytearray(d); struct.pack_into("<i", b, p, 1728053349); w("in-attribute-1.7GB.exr", bytes(b))
# Tiles of 16000 x 16000 pixels for the 64x32 image: OpenEXR allocates whole
# tiles (3.1 GB for a 16x12 image; tests/fuzz/regressions/image).
d = open(f"{t}/in-tiled.exr", "rb").read()
p = d.index(b"tiles\0tiledesc\0") + len(b"tiles\0tiledesc\0") + 4
b = bytearray(d); struct.pack_into("<II", b, p, 16000, 16000); w("huge-tiles.exr", bytes(b))
PY
mkdir "$T/a-folder"
formats="exr hdr pfm tif png"

for tool in $tools; do
    x=$(ext "$tool")
    fmts=$formats
    [ "$tool" = hdrfilter ] && fmts="$fmts samples"
    # Empty standard input.
    attempt "$tool" "empty stdin" 1 "$O/o.$x" "$tool - -o '$O/o.$x' < /dev/null"
    # Each format cut at 10 points.
    for f in $fmts; do
        size=$(stat -c %s "$T/in.$f")
        for k in 1 2 3 4 5 6 7 8 9 10; do
            head -c $((size * k / 11)) "$T/in.$f" > "$T/cut.$f"
            attempt "$tool" "$f cut at $((size * k / 11)) of $size bytes" 1 "$O/o.$x" \
                "$tool '$T/cut.$f' -o '$O/o.$x'"
        done
    done
    # Random bytes, bare and behind each format's magic.
    for r in bin exr pfm hdr samples; do
        attempt "$tool" "random bytes ($r)" 1 "$O/o.$x" "$tool '$T/random.$r' -o '$O/o.$x'"
    done
    # A header claiming 2^31 x 2^31 pixels.
    for f in $fmts; do
        attempt "$tool" "2^31 x 2^31 $f" 1 "$O/o.$x" "$tool '$T/huge.$f' -o '$O/o.$x'"
    done
    # EXRs whose chunk offsets, chunk sizes or attributes point past the
    # bytes present, named and on standard input: refused before OIIO
    # reads them (lib/inputcheck.cpp; lib/framestream.cpp for a stream).
    for f in "$T"/in-offset-*.exr "$T"/in-tiled-*.exr "$T"/in-chunk-*.exr "$T"/in-cut-in-table.exr \
             "$T"/in-attribute-1.7GB.exr; do
        b=$(basename "$f" .exr)
        attempt "$tool" "$b (file)" 1 "$O/o.$x" "$tool '$f' -o '$O/o.$x'" \
            "(damaged|truncated) OpenEXR (file|offset table)"
        attempt "$tool" "$b (stdin)" 1 "$O/o.$x" "$tool - -o '$O/o.$x' < '$f'" \
            "(damaged|truncated) OpenEXR (file|offset table)|OpenEXR header over"
    done
    attempt "$tool" "16000x16000 tiles (file)" 1 "$O/o.$x" "$tool '$T/huge-tiles.exr' -o '$O/o.$x'" \
        "OpenEXR header: tiles of 16000x16000 pixels for a 64x32 image"
    attempt "$tool" "16000x16000 tiles (stdin)" 1 "$O/o.$x" "$tool - -o '$O/o.$x' < '$T/huge-tiles.exr'" \
        "OpenEXR header: tiles of 16000x16000 pixels for a 64x32 image"
    # A folder as input.
    attempt "$tool" "a folder as input" 1 "$O/o.$x" "$tool '$T/a-folder' -o '$O/o.$x'"
    # An output in a folder that does not exist, or cannot be written (as
    # root, permissions do not stop a write: /proc takes no files).
    attempt "$tool" "output folder missing" 1 "$T/no-such-folder/o.$x" \
        "$tool '$T/in.exr' -o '$T/no-such-folder/o.$x'"
    if [ "$(id -u)" -eq 0 ]; then
        attempt "$tool" "output folder read-only" 1 "/proc/hdrfilm-o.$x" "$tool '$T/in.exr' -o '/proc/hdrfilm-o.$x'"
    else
        mkdir -p "$T/ro" && chmod 555 "$T/ro"
        attempt "$tool" "output folder read-only" 1 "$T/ro/o.$x" "$tool '$T/in.exr' -o '$T/ro/o.$x'"
    fi
    # Standard output to a full device.
    attempt "$tool" "stdout to /dev/full" 1 /dev/full "$tool '$T/in.exr' -o - > /dev/full"
    # A closed downstream: the tool sees EPIPE (SIGPIPE is ignored).  The
    # output is larger than the pipe (the tools ask for 256 KiB), so the tool
    # is still writing when the reader goes.
    attempt "$tool" "closed downstream" 1 "$O/none" \
        "$tool '$T/big.exr' -o - | head -c 100 > /dev/null; exit \${PIPESTATUS[0]}"
done

# A full disk while writing a file: a 64 KiB tmpfs, where one can be mounted
# (as root, outside a container that forbids it; skipped otherwise).  The
# line names the user's file, not the descriptor's /proc/self/fd/N path nor
# the hidden temporary that OpenEXR's writer opened, and says why, once:
# OpenEXR's "Failed to write pixel data ... File output failed." (and OIIO's
# TIFF and HDR messages) did not.
mkdir -p "$T/full"
if mount -t tmpfs -o size=64k hdrfilm-full "$T/full" 2>/dev/null; then
    # TOOL EXT [OPTIONS]: EXR from every tool but hdrdither (PNG), and the
    # other formats and compressions from hdrgamma.
    for run in "hdrfilter exr" "hdrbloom exr" "hdrtonemap exr" "hdrgamma exr" "hdrdither png" \
               "hdrgamma exr --compression zip" "hdrgamma exr -d half" "hdrgamma png -d uint16" \
               "hdrgamma tif" "hdrgamma hdr" "hdrgamma pfm"; do
        set -- $run
        tool=$1 x=$2; shift 2
        attempt "$tool" "disk full ($x $*)" 1 "$T/full/o.$x" "$tool '$SRC/data/courtyard.exr' $* -o '$T/full/o.$x'" \
            "^$tool: $T/full/o.$x: .*No space left on device$"
        if grep -Eq "/proc/self/fd|/\.o\.$x\." "$T/err"; then
            wrong=$((wrong + 1)); echo "FAIL: $tool, disk full: names another file: $(cat "$T/err")" >&2
        fi
        if [ "$(grep -o 'No space left on device' "$T/err" | wc -l)" -gt 1 ]; then
            wrong=$((wrong + 1)); echo "FAIL: $tool, disk full: says it twice: $(cat "$T/err")" >&2
        fi
        rm -f "$T/full/o.$x"
    done
    umount "$T/full"
else
    echo "(disk-full attempts skipped: no tmpfs can be mounted here)"
fi

# SIGTERM and SIGINT while writing a file: the signal is sent once the
# temporary file beside the output exists.  The tool removes it and dies by
# the signal (as a shell or make expects of an interrupted program).  On a
# busy machine the write may end, and the file be renamed into place,
# between the poll seeing the temporary and the signal: then the output is
# the whole of what an uninterrupted run writes (the tools' outputs are the
# same bytes run after run), which is no partial file, and is counted apart.
hdrfilter --resolution 2048x1024 "$SRC/data/courtyard.exr" -o "$T/big.exr"
# wait_for_temporary PID: sets seen=1 once a hidden temporary exists in $O,
# polled without a fork (the file lives for a few tens of ms), for up to
# 60 s while PID runs; seen=0 if it never did.
wait_for_temporary() {
    seen=0
    local until=$(( ${EPOCHREALTIME/./} + 60000000 )) f
    while [ "${EPOCHREALTIME/./}" -lt "$until" ] && kill -0 "$1" 2>/dev/null; do
        for f in "$O"/.[!.]*; do [ -e "$f" ] && seen=1; done
        [ "$seen" = 1 ] && break
    done
}
finished_first=0
for tool in $tools; do
    x=$(ext "$tool"); slow=zip; [ "$x" = png ] && slow=zip:9
    "$tool" "$T/big.exr" --compression $slow -o "$O/o.$x" && mv "$O/o.$x" "$T/whole.$x"
    for s in "TERM 15" "INT 2"; do
        set -- $s
        x=$(ext "$tool"); out=$O/o.$x had=0
        if [ $((tried % 2)) -eq 1 ]; then printf 'precious output %d\n' "$tried" > "$T/ref"; cp "$T/ref" "$out"; had=1; fi
        # A slow compression keeps the write (the window to hit) long on a
        # busy machine: zip EXR, zlib level 9 PNG.
        slow=zip; [ "$x" = png ] && slow=zip:9
        # A script's background job starts with SIGINT ignored (POSIX), and
        # a tool keeps a signal it was given ignored: here it is not.
        env --default-signal=INT "$tool" "$T/big.exr" --compression $slow -o "$out" 2> "$T/err" &
        pid=$!
        wait_for_temporary "$pid"
        if [ "$seen" = 0 ]; then
            wait "$pid"; wrong=$((wrong + 1)); tried=$((tried + 1))
            echo "FAIL: $tool, SIG$1: never saw the temporary file to interrupt" >&2
            rm -rf "${O:?}"/* "$O"/.[!.]* 2>/dev/null
            continue
        fi
        # Alive when signalled (not yet a zombie: /proc's state, read
        # without a fork just before the kill), a tool must die by the
        # signal (or fail with one line), even if its write had ended.
        alive=0
        if read -r stat < "/proc/$pid/stat" 2>/dev/null; then
            stat=${stat##*) }; [ "${stat%% *}" != Z ] && alive=1
        fi
        kill -s "$1" "$pid" 2>/dev/null || alive=0
        wait "$pid"
        rc=$?
        if [ "$alive" = 1 ] && [ "$rc" -eq 0 ]; then
            wrong=$((wrong + 1)); tried=$((tried + 1))
            echo "FAIL: $tool, SIG$1 while writing: exit 0, the signal ignored" >&2
            rm -rf "${O:?}"/* "$O"/.[!.]* 2>/dev/null
            continue
        fi
        if [ -e "$out" ] && cmp -s "$out" "$T/whole.$x" && ! ls -A "$O" | grep -q '^\.'; then
            finished_first=$((finished_first + 1)); tried=$((tried + 1))
            rm -rf "${O:?}"/* 2>/dev/null
            continue
        fi
        judge "$tool" "SIG$1 while writing" "sig:$2" $rc "$T/err" "$out" "$had"
    done
done
[ "$finished_first" -eq 0 ] || echo "($finished_first of the signals came after the write had ended: whole outputs)"

# A signal the tool was started with ignored stays ignored (nohup's SIGHUP,
# a background job's SIGINT): sent while the temporary exists, the run
# goes on and writes the whole output.
hdrgamma "$T/big.exr" --compression zip -o "$T/whole_g.exr"
for s in HUP INT; do
    out=$O/o.exr
    (trap '' HUP INT; exec hdrgamma "$T/big.exr" --compression zip -o "$out" 2> "$T/err") &
    pid=$!
    wait_for_temporary "$pid"
    kill -s $s "$pid" 2>/dev/null
    wait "$pid"
    rc=$?
    tried=$((tried + 1))
    if [ "$rc" -ne 0 ] || ! cmp -s "$out" "$T/whole_g.exr"; then
        wrong=$((wrong + 1))
        echo "FAIL: hdrgamma started with SIG$s ignored: exit $rc, output $(cmp -s "$out" "$T/whole_g.exr" && echo whole || echo 'not whole')" >&2
    fi
    rm -rf "${O:?}"/* "$O"/.[!.]* 2>/dev/null
done

echo "$tried bad inputs tried, $crashes crashes, $partial partial files ($wrong wrong answers)"
[ "$crashes" -eq 0 ] && [ "$partial" -eq 0 ] && [ "$wrong" -eq 0 ]
