#!/usr/bin/env bash
# hdrfilter on sample streams of several frames, as a user runs it.
#   tests/cli/test_samples.sh BINDIR SOURCEDIR
set -u
BIN=$1
SRC=$2
T=$(mktemp -d /tmp/hdrfilm-cli-samples-XXXXXX)
trap 'rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO

source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
# split2 FILE A B: FILE, two EXRs of equal size one after the other, into A and B.
split2() {
    local n; n=$(( $(stat -c %s "$1") / 2 ))
    head -c "$n" "$1" > "$2" && tail -c +"$((n + 1))" "$1" > "$3"
}
same() { idiff -q -a "$1" "$2" > /dev/null; }
export -f split2 same

# Two frames' records (awk, text), each also as a one-frame stream.
records() {  # records SEED N VALUE
    awk -v s="$1" -v n="$2" -v v="$3" 'BEGIN { srand(s);
        for (i = 0; i < n; i++) printf "%.6f %.6f %s 0.5 %.3f\n", rand() * 32, rand() * 24, v, rand() }'
}
header() {  # header FORMAT [SAMPLES]
    printf 'HDRSAMPLES 1\nresolution 32 24\nchannels R G B\nformat %s\n' "$1"
    [ -n "${2:-}" ] && printf 'samples %s\n' "$2"
    printf 'end\n'
}
records 3 8000 0.25 > "$T/a.rec"
records 4 6000 2.0 > "$T/b.rec"
{ header text; cat "$T/a.rec"; } > "$T/a.txt"
{ header text; cat "$T/b.rec"; } > "$T/b.txt"
{ header text 8000; cat "$T/a.rec"; header text 6000; cat "$T/b.rec"; } > "$T/two.txt"
tobin() { perl -e 'while (<STDIN>) { print pack("f<*", split) }'; }
export -f header tobin
{ header binary 8000; tobin < "$T/a.rec"; header binary 6000; tobin < "$T/b.rec"; } > "$T/two.bin"
{ header text 8000; cat "$T/a.rec"; header binary 6000; tobin < "$T/b.rec"; } > "$T/mixed"

check "one-frame runs" bash -c "hdrfilter --filter mitchell '$T/a.txt' -o '$T/a.exr' && hdrfilter --filter mitchell '$T/b.txt' -o '$T/b.exr'"
for s in two.txt two.bin mixed; do
    check "$s: two frames on standard output" bash -c "hdrfilter --filter mitchell '$T/$s' > '$T/$s.exr'"
    check "$s: they split into the two one-frame images" bash -c "split2 '$T/$s.exr' '$T/f1.exr' '$T/f2.exr' \
        && same '$T/f1.exr' '$T/a.exr' && same '$T/f2.exr' '$T/b.exr'"
done
check "through a pipe" bash -c "cat '$T/two.bin' | hdrfilter --filter mitchell | cat > '$T/p.exr' && split2 '$T/p.exr' '$T/f1.exr' '$T/f2.exr' \
    && same '$T/f1.exr' '$T/a.exr' && same '$T/f2.exr' '$T/b.exr'"
check "-v names the frames" bash -c "hdrfilter -v '$T/two.txt' 2>&1 >/dev/null | grep -q '^hdrfilter: frame 2: 6000 samples (0 outside'"

# Each frame is written when its records end: frame 1 is out while the renderer waits.
early() {
    rm -f "$T/early.exr" "$T/early.seen"
    { header binary 8000; tobin < "$T/a.rec"
      for i in $(seq 50); do [ -s "$T/early.exr" ] && break; sleep 0.1; done
      [ -s "$T/early.exr" ] && touch "$T/early.seen"
      header binary 6000; tobin < "$T/b.rec"; } | hdrfilter > "$T/early.exr" && [ -f "$T/early.seen" ]
}
check "a frame is written when its records end" early

# A one-frame stream with its count, to a file, and --write-every.
{ header text 8000; cat "$T/a.rec"; } > "$T/a_n.txt"
check "one frame with 'samples N' to a file" bash -c "hdrfilter --filter mitchell '$T/a_n.txt' -o '$T/an.exr' && same '$T/an.exr' '$T/a.exr'"
check "--write-every with 'samples N'" bash -c "hdrfilter --filter mitchell --write-every 3000 '$T/a_n.txt' -o '$T/w.exr' && same '$T/w.exr' '$T/a.exr'"
check "the tiny renderer's two frames" bash -c "python3 '$SRC/docs/examples/tiny_renderer.py' | hdrfilter --filter mitchell > '$T/tiny.exr' \
    && split2 '$T/tiny.exr' '$T/t1.exr' '$T/t2.exr' && iinfo '$T/t1.exr' | grep -q '320 x  200' \
    && iinfo '$T/t2.exr' | grep -q '320 x  200' && ! same '$T/t1.exr' '$T/t2.exr'"

expect_error 2 "^hdrfilter: several frames to one file '.*o.exr': give -o a frame pattern" "$T/o.exr" -- hdrfilter "$T/two.txt" -o "$T/o.exr"
# The same with --write-every, whose rewrites of frame 1 came first: the file
# the user had is put back (and none is left where there was none).
printf 'precious\n' > "$T/keep.exr"; cp "$T/keep.exr" "$T/keep.ref"
expect_error 2 "^hdrfilter: several frames to one file '.*keep.exr'" "" -- hdrfilter --write-every 1000 "$T/two.txt" -o "$T/keep.exr"
check "--write-every, several frames to one file: the file as it was" cmp "$T/keep.exr" "$T/keep.ref"
expect_error 2 "^hdrfilter: several frames to one file '.*new.exr'" "$T/new.exr" -- hdrfilter --write-every 1000 "$T/two.txt" -o "$T/new.exr"
check "--write-every, several frames to one file: no temporary left" bash -c "! ls -A '$T' | grep -q '^\.'"
# ... the same file: its mode and its other names (a hard link), through a
# symbolic link, and one its owner cannot read.
printf 'private\n' > "$T/priv.exr"; chmod 600 "$T/priv.exr"; ln -f "$T/priv.exr" "$T/priv2.exr"; ln -sf priv.exr "$T/plink.exr"
hdrfilter --write-every 1000 "$T/two.txt" -o "$T/plink.exr" 2>/dev/null
check "--write-every's usage error: the same file back, through the link" bash -c "[ -L '$T/plink.exr' ] \
    && [ \"\$(stat -c '%a %h' '$T/priv.exr')\" = '600 2' ] && [ '$T/priv.exr' -ef '$T/priv2.exr' ] && grep -q private '$T/priv.exr'"
printf 'unread\n' > "$T/wo.exr"; chmod 200 "$T/wo.exr"
hdrfilter --write-every 1000 "$T/two.txt" -o "$T/wo.exr" 2>/dev/null
check "--write-every's usage error: a file that cannot be read comes back" bash -c "chmod 600 '$T/wo.exr' && grep -q unread '$T/wo.exr'"
check "--write-every's usage error: no second name left" bash -c "! ls -A '$T' | grep -q '^\.'"
# --write-every to a pattern: each frame's rewrites go to its own file.
mkdir -p "$T/wp"
check "--write-every with a pattern" bash -c "hdrfilter --filter mitchell --write-every 1000 '$T/two.txt' -o '$T/wp/f.#.exr' \
    && [ \"\$(ls -A '$T/wp' | tr '\n' ' ')\" = 'f.0001.exr f.0002.exr ' ] && same '$T/wp/f.0001.exr' '$T/a.exr' && same '$T/wp/f.0002.exr' '$T/b.exr'"
# Header checks: a colour space the config lacks, a channel named twice.
{ printf 'HDRSAMPLES 1\nresolution 4 3\nchannels R G B\ncolorspace nonsense\nend\n0.5 0.5 1 2 3\n'; } > "$T/cs.txt"
expect_error 1 "^hdrfilter: .*cs.txt: header: unknown colour space 'nonsense' \(not in " "$T/cs.exr" -- hdrfilter "$T/cs.txt" -o "$T/cs.exr"
{ printf 'HDRSAMPLES 1\nresolution 4 3\nchannels R G B\ncolorspace ACEScg\nend\n0.5 0.5 1 2 3\n'; } > "$T/cs2.txt"
check "a colour space of the config" bash -c "hdrfilter '$T/cs2.txt' -o '$T/cs2.exr' && iinfo -v '$T/cs2.exr' | grep -q 'hdrfilm:ColorSpace: \"ACEScg\"'"
{ printf 'HDRSAMPLES 1\nresolution 4 3\nchannels R G B R\nend\n0.5 0.5 1 2 3 4\n'; } > "$T/dup.txt"
expect_error 1 "^hdrfilter: .*dup.txt: line 3: 'channels' names 'R' twice" "$T/dup.exr" -- hdrfilter "$T/dup.txt" -o "$T/dup.exr"
mkdir -p "$T/adir.exr"
expect_error 1 "^hdrfilter: .*adir.exr: is a folder, not an image" "" -- hdrfilter "$T/adir.exr" -o "$T/ad.exr"
{ header text 8000; cat "$T/a.rec"; header text 7000; cat "$T/b.rec"; } > "$T/short.txt"
expect_error 1 "^hdrfilter: $T/short.txt: frame 2 \(byte [0-9]+\): the stream ends after 6000 of 7000 records" "" -- hdrfilter "$T/short.txt"
{ header binary 8000; tobin < "$T/a.rec"; printf 'oops'; } > "$T/junk.bin"
expect_error 1 "^hdrfilter: -: frame 1 \(byte 0\): 4 bytes after its 8000 records are not a new header" "$T/o.exr" -- bash -c "hdrfilter -o '$T/o.exr' < '$T/junk.bin'"

# Two frames with the same number would write one file twice: the second is
# refused, frame 1's file kept whole.
H='resolution 4 3\nchannels R G B\nsamples 1\nend\n0.5 0.5 1 1 1\n'
printf "HDRSAMPLES 1\nframe 5\n${H}HDRSAMPLES 1\nframe 5\n${H}" > "$T/dup.txt"
expect_error 1 "^hdrfilter: $T/dup.txt \(frame 2\): frame number 5 again: $T/df.0005.exr is written already" "" -- \
    hdrfilter "$T/dup.txt" -o "$T/df.#.exr"
printf "HDRSAMPLES 1\nframe 5\n${H}" | hdrfilter -o "$T/df1.exr"
# (Pixels and frame number: a film's file carries the time it was written.)
check "duplicate frame number: frame 1's file written whole" bash -c \
    "idiff -q -a -fail 0 '$T/df.0005.exr' '$T/df1.exr' > /dev/null && iinfo -v '$T/df.0005.exr' | grep -q 'hdrfilm:Frame: 5'"
expect_error 2 "^hdrfilter: --write-every is for sample streams: an image input is filmed at once" "$T/we.exr" -- \
    hdrfilter "$SRC/data/courtyard.exr" --write-every 100 -o "$T/we.exr"
# Text records: a word that is not a whole number is named whole; a '#'
# ends the numbers.
for w in 1e 1,5 2x; do
    printf 'HDRSAMPLES 1\nresolution 4 3\nchannels R G B\nend\n0.5 0.5 1 1 1\n0.5 0.5 %s 1 1\n' "$w" > "$T/word.txt"
    expect_error 1 "^hdrfilter: $T/word.txt: line 6: '$w' is not a number$" "$T/word.exr" -- hdrfilter "$T/word.txt" -o "$T/word.exr"
done
printf 'HDRSAMPLES 1\nresolution 4 3\nchannels R G B\nend\n0.5 0.5 1 2 3 # first\n1.5 0.5 1e3 -2.5E-2 4#second\n' > "$T/c.txt"
check "text records: a trailing # comment" bash -c "hdrfilter '$T/c.txt' --filter box -o '$T/c.exr' && \
    oiiotool --dumpdata '$T/c.exr' | grep -q 'Pixel (0, 0): 1.0* 2.0* 3.0*$' && \
    oiiotool --dumpdata '$T/c.exr' | grep -q 'Pixel (1, 0): 1000.0* 0.0* 4.0*$'"
# Image mode keeps a cropped (or overscanned) image's windows, scaled with
# --resolution; the pixels away from the crop's edges are the whole image's.
oiiotool "$SRC/data/courtyard.exr" --resize 256x128 --clamp:min=0 --compression zip -o "$T/full.exr"
oiiotool "$T/full.exr" --crop 100x50+20+10 --compression zip -o "$T/crop.exr"
oiiotool "$T/full.exr" --fullsize 200x100+10+10 --compression zip -o "$T/over.exr"
windows() { iinfo -v "$1" | sed -nE 's/^.* ([0-9]+) x +([0-9]+), .*channel.*/size \1x\2/p; s/^ *pixel data origin: (.*)/data \1/p;
    s/^ *full\/display size: (.*)/full \1/p; s/^ *full\/display origin: (.*)/origin \1/p' | tr '\n' ' '; }
export -f windows
check "image mode keeps a crop's windows" bash -c "hdrfilter '$T/crop.exr' -o '$T/c.exr' && \
    [ \"\$(windows '$T/c.exr')\" = 'size 100x50 data x=20, y=10 full 256 x 128 origin 0, 0 ' ] && idiff -q -a -fail 0 '$T/crop.exr' '$T/c.exr' > /dev/null"
check "image mode keeps an overscan's windows" bash -c "hdrfilter '$T/over.exr' -o '$T/o.exr' && \
    [ \"\$(windows '$T/o.exr')\" = 'size 256x128 full 200 x 100 origin 10, 10 ' ] && idiff -q -a -fail 0 '$T/over.exr' '$T/o.exr' > /dev/null"
for c in "128x64 box 50x25+10+5 30x14+20+10 'size 50x25 data x=10, y=5 full 128 x 64 origin 0, 0 '" \
         "512x256 mitchell 200x100+40+20 100x60+80+40 'size 200x100 data x=40, y=20 full 512 x 256 origin 0, 0 '"; do
    eval "set -- $c"
    check "image mode, a crop at --resolution $1 ($2): windows $3, the inside $4 the whole image's" bash -c "
        hdrfilter '$T/crop.exr' --resolution $1 --filter $2 -o '$T/c1.exr' && hdrfilter '$T/full.exr' --resolution $1 --filter $2 -o '$T/c2.exr' &&
        [ \"\$(windows '$T/c1.exr')\" = '$5' ] && oiiotool '$T/c1.exr' --crop $4 -o '$T/a.exr' && oiiotool '$T/c2.exr' --crop $4 -o '$T/b.exr' &&
        idiff -q -a -fail 0 '$T/a.exr' '$T/b.exr' > /dev/null"
done
finish cli_samples
