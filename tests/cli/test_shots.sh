#!/usr/bin/env bash
# Shots as a user runs them (docs/sequences.md): streams of several frames,
# frame sequences, --frames, bad frames in the middle, bounded memory,
# temporal adaptation, progress, and docs/examples/shot.mk.
#   tests/cli/test_shots.sh BINDIR SOURCEDIR
set -u
BIN=$(cd "$1" && pwd)
SRC=$(cd "$2" && pwd)
IMG=$SRC/data/courtyard.exr
T=$(mktemp -d /tmp/hdrfilm-shots-XXXXXX)
trap 'rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO
cd "$T"

source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
same() { cmp -s "$1" "$2"; }

# A small shot: six frames of different exposure, one of another size and
# one with alpha, as EXR files numbered 1001..1006 (each carries its number).
mkdir -p shot
for i in 1 2 3 4 5 6; do
    case $i in
        3) extra="--resize 96x40" ;;
        5) extra="--ch R,G,B,A=0.5" ;;
        *) extra="" ;;
    esac
    oiiotool --nosoftwareattrib "$IMG" --resize 128x64 $extra --mulc "$(echo "0.25 * $i" | bc -l)" \
        -d float --compression zip -o "src.$i.exr"
done
cat src.{1,2,3,4,5,6}.exr | hdrgamma --to lin_rec709 -o 'shot/f.%04d.exr'
check "a stream written as a sequence numbers its frames 1..6" \
    bash -c "[ \$(ls shot | wc -l) = 6 ] && [ -f shot/f.0001.exr ] && [ -f shot/f.0006.exr ]"
check "frame number travels in the header" \
    bash -c "iinfo -v shot/f.0004.exr | grep -q 'hdrfilm:Frame: 4'"

# --- a stream gives, frame for frame, the bytes of one run per frame -------
for tool in "hdrgamma --display sRGB" "hdrtonemap --op reinhard02" "hdrtonemap --op durand02" \
            "hdrbloom --radius 0.1" "hdrfilter --filter mitchell --resolution 64x32" \
            "hdrdither --bits 8 --format exr"; do
    name=${tool%% *}
    # Each variant writes the same names (hdrdither's seed is the name).
    rm -rf s p q o.*.exr; mkdir s p q
    cat shot/f.000{1,2,3,4,5,6}.exr | $tool -o 'o.#.exr' 2>/dev/null; mv o.*.exr s/
    $tool 'shot/f.#.exr' -o 'o.#.exr' 2>/dev/null; mv o.*.exr q/
    for i in 1 2 3 4 5 6; do
        $tool "shot/f.000$i.exr" -o "o.000$i.exr" 2>/dev/null
    done
    mv o.*.exr p/
    good=1
    for i in 1 2 3 4 5 6; do
        same "s/o.000$i.exr" "p/o.000$i.exr" && same "q/o.000$i.exr" "p/o.000$i.exr" || good=0
    done
    check "$tool: stream, sequence and one run per frame give the same bytes" [ $good = 1 ]
done
# The stream itself: frames out one after another, each a complete EXR.
cat shot/f.000{1,2,3}.exr | hdrgamma > stream.exr
hdrgamma shot/f.0001.exr > first.exr
check "tool > x.exr of a stream: a valid EXR, its first frame" \
    bash -c "cmp -s -n \$(stat -c %s first.exr) stream.exr first.exr && iinfo stream.exr | grep -q '128 x   64'"
check "a stream through a pipe to a sequence" bash -c "hdrgamma < stream.exr -o 'r.#.exr' && [ -f r.0003.exr ] && ! [ -e r.0004.exr ]"

# The whole chain, per shot through streams and per frame, to PNG sequences.
rm -rf chain-a chain-b; mkdir chain-a chain-b
hdrbloom --radius 0.1 'shot/f.#.exr' | hdrtonemap --op reinhard02 | hdrgamma \
    | hdrdither --bits 8 -o 'chain-a/o.#.png'
for i in 1 2 3 4 5 6; do
    hdrbloom --radius 0.1 shot/f.000$i.exr | hdrtonemap --op reinhard02 | hdrgamma \
        | hdrdither --bits 8 -o chain-b/o.000$i.png
done
good=1
for i in 1 2 3 4 5 6; do same chain-a/o.000$i.png chain-b/o.000$i.png || good=0; done
check "chain to PNG: stream and per-frame runs give the same bytes" [ $good = 1 ]
check "dither noise differs from frame to frame" \
    bash -c "hdrgamma src.2.exr | hdrdither --format exr > d1.exr && (hdrgamma src.2.exr; hdrgamma src.2.exr) | hdrdither --format exr > dd.exr \
             && hdrgamma --to lin_rec709 < dd.exr -o 'dd.#.exr' && hdrgamma --to lin_rec709 d1.exr -o d1l.exr \
             && ! idiff -q -a dd.0001.exr dd.0002.exr > /dev/null && idiff -q -a -fail 0 dd.0001.exr d1l.exr > /dev/null"

# --- every layout a stream may hold -----------------------------------------
for c in zip piz dwab none; do oiiotool --nosoftwareattrib src.1.exr --compression $c -o c_$c.exr; done
oiiotool --nosoftwareattrib src.2.exr --tile 32 32 -o c_tiled.exr
hdrgamma --to lin_rec709 --format pfm src.4.exr > c_pfm.pfm
cat c_zip.exr c_piz.exr c_dwab.exr c_tiled.exr c_pfm.pfm c_none.exr | hdrgamma --to lin_rec709 -o 'lay.#.exr'
good=1
i=1
for f in c_zip.exr c_piz.exr c_dwab.exr c_tiled.exr c_pfm.pfm c_none.exr; do
    hdrgamma --to lin_rec709 "$f" -o single.exr
    idiff -q -a -fail 0 "lay.000$i.exr" single.exr > /dev/null || { good=0; echo "layout $f differs" >&2; }
    i=$((i + 1))
done
check "cat of zip, piz, dwab, tiled, PFM and plain EXR is read frame by frame" [ $good = 1 ]
# A MIP-mapped texture is read at its first level, and written as one level:
# its output, to a file or a stream, is a sound EXR (it used to announce the
# texture's levels and hold only the first).
oiiotool --nosoftwareattrib src.2.exr -otex c_mip.exr
for tool in hdrgamma hdrbloom hdrtonemap hdrdither; do
    check "$tool: MIP-mapped input gives a one-level file every reader reads" \
        bash -c "$tool c_mip.exr -o mip_out.exr && ! oiiotool --info -v mip_out.exr | grep -q 'MIP-map levels' \
                 && oiiotool -i:mip=1 mip_out.exr -o mip_l.exr && $tool c_mip.exr | hdrgamma > /dev/null"
done
cat c_pfm.pfm c_pfm.pfm | hdrgamma --to lin_rec709 -o 'pf.#.exr'
check "cat of PFM files" bash -c "[ -f pf.0002.exr ] && ! [ -e pf.0003.exr ]"

# --- patterns and --frames ---------------------------------------------------
mkdir -p pat
for i in 7 8 9; do cp shot/f.000$((i - 6)).exr pat/h.000$i.exr; cp shot/f.000$((i - 6)).exr pat/a.$i.exr; done
hdrgamma 'pat/h.#.exr' -o 'pat/o1.%04d.exr'
check "# in, %04d out" bash -c "[ -f pat/o1.0007.exr ] && [ -f pat/o1.0009.exr ]"
hdrgamma 'pat/a.@.exr' -o 'pat/o2.@@@.exr'
check "@ in, @@@ out" bash -c "[ -f pat/o2.007.exr ] && [ -f pat/o2.009.exr ]"
hdrgamma 'pat/h.%04d.exr' --frames 7-9x2 -o 'pat/o3.#.exr'
check "--frames with a step" bash -c "[ -f pat/o3.0007.exr ] && [ -f pat/o3.0009.exr ] && ! [ -e pat/o3.0008.exr ]"
hdrgamma 'pat/h.#.exr' --frames 9,7 -o 'pat/o4.#.exr'
check "--frames as a list" bash -c "[ -f pat/o4.0007.exr ] && [ -f pat/o4.0009.exr ] && ! [ -e pat/o4.0008.exr ]"
hdrgamma 'pat/h.#.exr' --frames 7-8 -o 'pat/o6.#.exr'
check "--frames as a range" bash -c "[ -f pat/o6.0007.exr ] && [ -f pat/o6.0008.exr ] && ! [ -e pat/o6.0009.exr ]"
hdrgamma pat/h.0008.exr pat/h.0007.exr -o 'pat/o5.#.exr'
check "several names are a sequence, numbered by the numbers their names end in" bash -c \
    "[ -f pat/o5.0007.exr ] && [ -f pat/o5.0008.exr ] && ! ls pat/o5.000[12].exr 2>/dev/null \
     && iinfo -v pat/o5.0008.exr | grep -q 'hdrfilm:Frame: 8' && idiff -q pat/o5.0008.exr pat/o6.0008.exr >/dev/null"
# (Copies without the hdrfilm:Frame the shot's frames carry, which would number them.)
oiiotool pat/h.0007.exr --eraseattrib hdrfilm:Frame -d float -o pat/first.exr
oiiotool pat/h.0008.exr --eraseattrib hdrfilm:Frame -d float -o pat/second.exr
hdrgamma pat/second.exr pat/first.exr -o 'pat/o7.#.exr'
check "several names without numbers: numbered by their place" bash -c \
    "[ -f pat/o7.0001.exr ] && [ -f pat/o7.0002.exr ] && idiff -q pat/o7.0001.exr pat/o6.0008.exr >/dev/null"
hdrtonemap --stats-in 'st-none.#.json' "$IMG" > /dev/null 2> nomatch.txt
check "--stats-in pattern matching nothing is an error" grep -q "no file matches" nomatch.txt
for spec in "1-" "a-b" "1-10x0" "1,,2" "" "3x" "99999999999" "1-2147483648" "1--2147483649"; do
    expect_error 2 "^hdrgamma: --frames: '$spec'" "" -- hdrgamma 'pat/h.#.exr' --frames "$spec"
done
expect_error 2 "^hdrgamma: --frames selects frames of a pattern" "" -- hdrgamma "$IMG" --frames 1-3
# Standard input is a stream, not a pattern: --frames was ignored there (an
# output pattern alone, as of hdrfilter's sample streams, gives it nothing).
expect_error 2 "^hdrgamma: --frames selects frames of a pattern INPUT \(f.#.exr\); standard input has none" "" -- \
    bash -c "hdrgamma --frames 1-3 < '$IMG' > /dev/null"
printf 'HDRSAMPLES 1\nresolution 4 3\nchannels R G B\nsamples 1\nend\n0.5 0.5 1 1 1\n' > fr_s.txt
expect_error 2 "^hdrfilter: --frames selects frames of a pattern INPUT" "" -- \
    bash -c "cat fr_s.txt fr_s.txt | hdrfilter --frames 2 -o 'fr.#.exr'"
check "--frames with standard input: nothing written" bash -c "! ls fr.* 2>/dev/null | grep -q ."
# Two frame markers in one name: the second was taken as literal text
# (q.0001.#.exr), for an output, and for an input with --frames.
expect_error 2 "^hdrgamma: q.#.#.exr: more than one frame pattern \('#' and '#'\)" "" -- \
    hdrgamma no-such-input.exr -o 'q.#.#.exr'
expect_error 2 "^hdrgamma: q.#.%04d.exr: more than one frame pattern \('#' and '%04d'\)" "" -- \
    bash -c "cat shot/f.0001.exr shot/f.0002.exr | hdrgamma -o 'q.#.%04d.exr'"
cp pat/h.0007.exr pat/h.0007.0007.exr
expect_error 2 "^hdrgamma: pat/h.#.#.exr: more than one frame pattern \('#' and '#'\)" "" -- \
    hdrgamma 'pat/h.#.#.exr' --frames 7 -o q.exr
expect_error 2 "^hdrgamma: pat/h.@.%d.exr: more than one frame pattern" "" -- hdrgamma 'pat/h.@.%d.exr' -o 'q.#.exr'
rm pat/h.0007.0007.exr
check "two frame markers: nothing written" bash -c "! ls q.* 2>/dev/null | grep -q ."
# hdrtonemap's statistics files alike: --stats-out 'sq.#.#.json' wrote
# sq.0001.#.json, and 'sq.%4d.json' sq.0001.json, without a word.
expect_error 2 "^hdrtonemap: sq.#.#.json: more than one frame pattern \('#' and '#'\) \(try 'hdrtonemap --help'\)$" "" -- \
    hdrtonemap 'pat/h.#.exr' --stats-out 'sq.#.#.json'
expect_error 2 "^hdrtonemap: sq.#.%04d.json: more than one frame pattern \('#' and '%04d'\)" "" -- \
    hdrtonemap 'pat/h.#.exr' --stats-out 'sq.#.%04d.json' -o 'q.#.exr'
expect_error 2 "^hdrtonemap: sq.%4d.json: '%4d' pads with spaces" "" -- hdrtonemap "$IMG" --stats-out 'sq.%4d.json'
expect_error 2 "^hdrtonemap: sq.#.@.json: more than one frame pattern \('#' and '@'\)" "" -- \
    hdrtonemap --stats-in 'sq.#.@.json' "$IMG" -o q.exr
check "two frame markers in --stats-out: nothing written" bash -c "! ls sq.* q.* 2>/dev/null | grep -q ."
expect_error 1 "^hdrgamma: pat/h.0010.exr: no such file \(frame 4 of 5\)" "" -- hdrgamma 'pat/h.#.exr' --frames 7-11 -o 'pat/m.#.exr'
check "a missing frame: nothing written" bash -c "! ls pat/m.* 2>/dev/null | grep -q ."
# A frame that is there but not an image, or cut short: found before anything
# is written too (its header and offsets checked, every tool alike).
mkdir -p bad
for i in 1 2 4; do cp "shot/f.000$i.exr" "bad/b.$i.exr"; done
echo garbage > bad/b.3.exr
head -c 2000 shot/f.0005.exr > bad/b.5.exr
for tool in hdrgamma hdrtonemap hdrbloom hdrdither hdrfilter; do
    x=exr; [ "$tool" = hdrdither ] && x=png
    expect_error 1 "^$tool: bad/b.3.exr: not an image .* \(frame 3 of 5\)$" "" -- $tool 'bad/b.@.exr' -o "bad/o.$tool.#.$x"
done
expect_error 1 "^hdrgamma: bad/b.5.exr: .*(truncated|past its end|short).* \(frame 4 of 4\)$" "" -- \
    hdrgamma 'bad/b.@.exr' --frames 1,2,4,5 -o 'bad/o.t.#.exr'
check "an unreadable frame: nothing written" bash -c "! ls bad/o.* 2>/dev/null | grep -q ."
expect_error 1 "^hdrgamma: pat/z.#.exr: no file matches" "" -- hdrgamma 'pat/z.#.exr' -o 'x.#.exr'
# A file that a pattern names with a number beyond int was skipped unsaid
# (pat/h.#.exr was 3 frames, the fourth file lost): bad input, named.
cp pat/h.0007.exr pat/h.99999999999.exr
expect_error 1 "^hdrgamma: pat/h.99999999999.exr: frame number 99999999999 is out of range \(-2147483648 to 2147483647\) for the pattern 'pat/h.#.exr'$" "" -- \
    hdrgamma 'pat/h.#.exr' -o 'big.#.exr'
check "a frame number beyond int: nothing written" bash -c "! ls big.* 2>/dev/null | grep -q ."
check "--frames picks the frames within int beside it" bash -c \
    "hdrgamma 'pat/h.#.exr' --frames 7-9 -o 'big.#.exr' && ls big.* | wc -l | grep -qx 3"
rm pat/h.99999999999.exr big.*
touch stb.0001.json stb.-2147483649.json
expect_error 1 "^hdrtonemap: stb.-2147483649.json: frame number -2147483649 is out of range" "" -- \
    hdrtonemap --stats-in 'stb.#.json' "$IMG" -o big.exr
rm stb.*
expect_error 2 "^hdrgamma: 3 frames to one file 'one1.exr': give -o a frame pattern" "" -- hdrgamma 'pat/h.#.exr' -o one1.exr
expect_error 2 "^hdrgamma: several frames to one file 'one2.exr'" "" -- bash -c "cat shot/f.0001.exr shot/f.0002.exr | hdrgamma -o one2.exr"
check "several frames to one file: nothing written" bash -c "! [ -e one1.exr ] && ! [ -e one2.exr ]"
# What the outputs of a sequence would do wrong is refused before any is
# written: an output that is an input frame read later (it would read back
# the run's own frame 1), a frame number twice, an output that is a folder.
rm -rf ow; mkdir ow
cp shot/f.0001.exr ow/a.exr; cp shot/f.0002.exr ow/b.exr
hdrgamma shot/f.0003.exr -o ow/o.0001.exr
cp ow/o.0001.exr ow/o1_before.exr
expect_error 1 "^hdrgamma: ow/o.0001.exr: the output of frame 1 is input frame 3 of 3, which it would overwrite before it is read$" "" -- \
    hdrgamma ow/a.exr ow/b.exr ow/o.0001.exr -o 'ow/o.#.exr'
check "refused: nothing written, the input kept" bash -c "cmp -s ow/o.0001.exr ow/o1_before.exr && ! [ -e ow/o.0002.exr ]"
check "in place, each frame over its own input, is allowed" bash -c \
    "cp shot/f.0001.exr ow/p.0001.exr && cp shot/f.0002.exr ow/p.0002.exr && hdrgamma 'ow/p.#.exr' -o 'ow/p.#.exr' \
     && hdrgamma shot/f.0002.exr -o ow/want2.exr && cmp -s ow/p.0002.exr ow/want2.exr"
expect_error 1 "^hdrgamma: pat/h.0007.exr: frame number 7 again \(frame 2 of 2\): its output ow/x.0007.exr is also that of pat/h.0007.exr" "" -- \
    hdrgamma --frames 7,7 'pat/h.#.exr' -o 'ow/x.#.exr'
expect_error 1 "^hdrgamma: shot/f.0001.exr: frame number 1 again \(frame 2 of 3\)" "" -- \
    hdrgamma ow/a.exr 'shot/f.#.exr' --frames 1-2 -o 'ow/m.#.exr'
mkdir ow/y.0008.exr
expect_error 1 "^hdrgamma: ow/y.0008.exr: is a folder, not a file to write \(frame 2 of 3\)$" "" -- hdrgamma 'pat/h.#.exr' -o 'ow/y.#.exr'
check "none of the refused runs wrote a frame" bash -c "! ls ow | grep -Eq '^(x|m)\.0|^y\.000[79]'"

# Standard output carries several frames as EXR or PFM only: a reader takes
# any other format as one frame, and the rest was lost without a word.
expect_error 2 "^hdrgamma: 3 frames to standard output as png: a stream of several frames is EXR or PFM" "" -- \
    bash -c "hdrgamma 'pat/h.#.exr' --frames 7-9 --format png > sev.png"
check "several PNG frames to standard output: nothing written" test ! -s sev.png
expect_error 2 "^hdrgamma: several frames to standard output as tiff" "" -- \
    bash -c "cat shot/f.0001.exr shot/f.0002.exr | hdrgamma --format tiff > sev.tif"
check "several TIFF frames of a stream: nothing written" test ! -s sev.tif
printf 'HDRSAMPLES 1\nresolution 4 3\nchannels R G B\nsamples 1\nend\n0.5 0.5 1 1 1\n' > one_s.txt
cat one_s.txt one_s.txt > two_s.txt
expect_error 2 "^hdrfilter: several frames to standard output as png" "" -- \
    bash -c "hdrfilter --format png < two_s.txt > sev.png"
# (PFM has no header attributes: its frames are numbered by their place.)
check "hdrgamma: a PFM stream of 3 frames reads back as 3" \
    bash -c "hdrgamma 'pat/h.#.exr' --frames 7-9 --format pfm | hdrgamma -o 'pfs.#.exr' && [ -f pfs.0003.exr ] && ! [ -e pfs.0004.exr ]"
# What follows a PNG on standard input is not dropped without a word.
hdrgamma src.1.exr -o one.png
expect_error 1 "^hdrdither: -: several PNG images \(the second at byte $(stat -c %s one.png)\)" "" -- \
    bash -c "cat one.png one.png | hdrdither -o two_png.png"
expect_error 1 "^hdrdither: -: 5 bytes after the PNG image's end" "" -- \
    bash -c "(cat one.png; echo junk) | hdrdither -o junk_png.png"
check "one PNG on standard input still reads" bash -c "hdrdither < one.png -o one_back.png"

# --- each frame written as soon as it is done ---------------------------------
# Frame 1's result is on the output, all of it (the size of a run on frame 1
# alone), while the input's frame 2 is held back: neither the reader nor the
# writer's buffer waits for more.
early() {  # early TOOL [OPTION...]
    local tool=$1 x=exr want; shift
    rm -f "early.$tool" "early.$tool.seen"
    want=$($tool "$@" < shot/f.0001.exr | wc -c)
    { cat shot/f.0001.exr
      for _ in $(seq 100); do [ "$(stat -c %s "early.$tool")" = "$want" ] && break; sleep 0.1; done
      [ "$(stat -c %s "early.$tool")" = "$want" ] && touch "early.$tool.seen"
      cat shot/f.0002.exr; } | $tool "$@" > "early.$tool" && [ -f "early.$tool.seen" ]
}
for tool in hdrbloom hdrtonemap hdrgamma hdrfilter; do
    check "$tool writes frame 1 before frame 2 arrives" early $tool
done
# hdrdither's standard output is PNG, one frame: a stream of them is EXR.
check "hdrdither writes frame 1 before frame 2 arrives" early hdrdither --format exr

# --- bad input in the middle of a stream -------------------------------------
head -c 5000 shot/f.0002.exr > trunc.exr
rm -rf bad; mkdir bad
expect_error 1 "^hdrgamma: -: frame 2 \(byte [0-9]+\): truncated" "" -- bash -c "cat shot/f.0001.exr trunc.exr | hdrgamma -o 'bad/o.#.exr'"
check "truncated frame 2: frame 1 written whole, nothing else" \
    bash -c "hdrgamma shot/f.0001.exr -o want.exr && cmp -s bad/o.0001.exr want.exr && [ \$(ls -A bad | wc -l) = 1 ]"
rm -rf bad; mkdir bad
expect_error 1 "^hdrgamma: -: frame 2 \(byte [0-9]+\): " "" -- bash -c "cat shot/f.0001.exr trunc.exr shot/f.0003.exr | hdrgamma -o 'bad/o.#.exr'"
check "truncated frame 2: frame 1 written whole, nothing else" \
    bash -c "hdrgamma shot/f.0001.exr -o want.exr && cmp -s bad/o.0001.exr want.exr && [ \$(ls -A bad | wc -l) = 1 ]"
expect_error 1 "^hdrgamma: -: frame 2 \(byte [0-9]+\): not an OpenEXR or PFM frame" "" -- bash -c "(cat shot/f.0001.exr; echo garbage; cat shot/f.0002.exr) | hdrgamma > bad/s.exr"
hdrgamma shot/f.0001.exr > want1.exr
check "garbage after frame 1: the stream ends after frame 1, complete" same bad/s.exr want1.exr
# The other tools alike: frame 1 whole in its file, then one line, exit 1.
# (hdrdither's noise comes from the output's name: the same name both times.)
for tool in hdrbloom hdrtonemap hdrdither hdrfilter; do
    x=exr; [ "$tool" = hdrdither ] && x=png
    rm -rf bad; mkdir bad
    $tool shot/f.0001.exr -o "bad/o.0001.$x" && mv "bad/o.0001.$x" "want.$x"
    expect_error 1 "^$tool: -: frame 2 \(byte [0-9]+\): truncated" "" -- bash -c "cat shot/f.0001.exr trunc.exr | $tool -o 'bad/o.#.$x'"
    check "$tool: truncated frame 2: frame 1 written whole, nothing else" \
        bash -c "cmp -s 'bad/o.0001.$x' 'want.$x' && [ \$(ls -A bad | wc -l) = 1 ]"
done

# --- damage only the pixels show, in the middle of a sequence of files ---------
# Found when the frame's turn comes (the header check passes it): one line
# naming the frame as the header check's errors do, the frames before written.
rm -rf dmg; mkdir dmg
for i in 1 2 4; do cp "shot/f.000$i.exr" "dmg/c.$i.exr"; done
python3 - src.1.exr dmg/c.3.exr <<'PY'
import sys
d = bytearray(open(sys.argv[1], "rb").read())
for i in range(len(d) - 200, len(d) - 10):  # inside the last chunk's zip data
    d[i] ^= 0x5a
open(sys.argv[2], "wb").write(d)
PY
printf 'PF\n2 1\n-1.0\n\000\000\300\177\000\000\200\077\000\000\200\077\000\000\200\077\000\000\200\077\000\000\200\077' > dmg/nan.pfm
expect_error 1 "^hdrgamma: dmg/c.3.exr: .+ \(frame 3 of 4\)$" "" -- hdrgamma 'dmg/c.@.exr' -o 'dmg/o.#.exr'
check "damaged pixels in frame 3: frames 1 and 2 written, nothing else" \
    bash -c "[ -f dmg/o.0002.exr ] && ! ls dmg/o.000[34].exr 2>/dev/null | grep -q ."
expect_error 1 "^hdrgamma: dmg/nan.pfm: 1 pixel is NaN or Inf \(--nonfinite error\) \(frame 3 of 4\)$" "" -- \
    hdrgamma --nonfinite error dmg/c.1.exr dmg/c.2.exr dmg/nan.pfm dmg/c.4.exr -o 'dmg/n.#.exr'
expect_error 1 "^hdrgamma: dmg/nan.pfm: 1 pixel is NaN or Inf \(--nonfinite error\)$" "" -- \
    hdrgamma --nonfinite error dmg/nan.pfm -o dmg/one.exr

# --- bounded memory: 200 frames hold no more than 20 ---------------------------
oiiotool --nosoftwareattrib "$IMG" --resize 64x32 -d float --compression none -o tiny.exr
for i in $(seq 20); do cat tiny.exr; done > s20.exr
for i in $(seq 10); do cat s20.exr; done > s200.exr
# Under AddressSanitizer (make test-sanitize) freed memory waits in ASan's
# quarantine (256 MB) before it is reused, so the resident size grows with the
# number of allocations until the quarantine is full: that measures ASan, not
# the tool (20 against 200 frames: 223 596 against 319 896 KiB peak).  The quarantine is off
# for these two runs (the options are ignored without ASan).
peak() {
    ASAN_OPTIONS="${ASAN_OPTIONS:-}${ASAN_OPTIONS:+:}quarantine_size_mb=0:thread_local_quarantine_size_kb=0" \
        /usr/bin/time -f %M -o mem.txt bash -c "exec hdrgamma < $1 > /dev/null"
    tail -1 mem.txt
}
m20=$(peak s20.exr); m200=$(peak s200.exr)
check "peak memory for 200 frames ($m200 KiB) within 5% of 20 frames' ($m20 KiB)" \
    [ "$m200" -le $((m20 + m20 / 20)) ]

# --- hdrtonemap over a shot -----------------------------------------------------
# --stats-out of a run equals merging its per-frame files.
hdrtonemap 'shot/f.#.exr' --stats-out st.#.json
hdrtonemap 'shot/f.#.exr' --stats-out run.json
hdrtonemap --stats-in st.0001.json st.0002.json st.0003.json st.0004.json st.0005.json st.0006.json --stats-out merged.json
check "--stats-out of a run = its per-frame files merged" same run.json merged.json
# --frames picks the files of a --stats-in pattern, with no INPUT (docs/farm.md's merge step).
hdrtonemap --stats-in 'st.#.json' --frames 1-6 --stats-out merged_frames.json
check "--frames with --stats-in's pattern and no INPUT merges those files" same merged_frames.json merged.json
hdrtonemap --stats-in run.json 'shot/f.#.exr' -o 'm1.#.exr'
hdrtonemap --stats-in st.0001.json st.0002.json st.0003.json st.0004.json st.0005.json st.0006.json shot/f.0004.exr -o m2.exr
check "--stats-in maps every frame with the shot's statistics" same m1.0004.exr m2.exr
# --adapt-frames: a constant shot gives constant output.
for i in 1 2 3 4; do cat src.2.exr; done | hdrtonemap --adapt-frames 3 -o 'const.#.exr'
expect_error 1 "^hdrgamma: - \\(frame 2\\): frame number 2 again: rep.0002.exr is written already" "" -- \
    bash -c "cat shot/f.0002.exr shot/f.0002.exr | hdrgamma -o 'rep.#.exr'"

check "--adapt-frames on a constant shot: every frame as the first" \
    bash -c "for i in 2 3 4; do idiff -q -a -fail 0 const.0001.exr const.000\$i.exr > /dev/null || exit 1; done"
expect_error 2 "^hdrtonemap: --stats-in and --adapt-frames are alternatives" "" -- hdrtonemap --adapt-frames 3 --stats-in run.json "$IMG"

# --- progress ----------------------------------------------------------------
if command -v script > /dev/null; then
    script -qec "hdrgamma 'shot/f.#.exr' -o 'pg.#.exr'" /dev/null > tty.txt 2>&1
    check "progress on a terminal" grep -q "frame 6 of 6" tty.txt
    hdrgamma 'shot/f.#.exr' -o 'pg.#.exr' 2> pipe.txt
    check "no progress on a pipe" bash -c "! grep -q 'frames/s' pipe.txt"
    hdrgamma 'shot/f.#.exr' -o 'pg.#.exr' --progress 2> forced.txt
    check "--progress forces it" grep -q "frame 6 of 6" forced.txt
    script -qec "hdrgamma 'shot/f.#.exr' -o 'pg.#.exr' --no-progress" /dev/null > tty2.txt 2>&1
    check "--no-progress on a terminal" bash -c "! grep -q 'frames/s' tty2.txt"
    # One frame that takes 3 s (a sample stream that pauses): the line shows
    # while it is made, from about 2 s, and not for a quick one-frame run.
    script -qec "bash -c '( printf \"HDRSAMPLES 1\nresolution 4 2\nchannels R G B\nend\n0.5 0.5 1 1 1\n\"; sleep 3; \
        echo 1.5 0.5 2 2 2 ) | hdrfilter --filter box -o slow.exr'" /dev/null > tty3.txt 2>&1
    check "progress while one long frame is made" bash -c "grep -q 'hdrfilter: frame 1, [23] s' tty3.txt && [ -f slow.exr ]"
    script -qec "hdrgamma shot/f.0001.exr -o quick.exr" /dev/null > tty4.txt 2>&1
    check "no progress for one quick frame" bash -c "[ -f quick.exr ] && ! grep -q 'frame 1' tty4.txt"
else
    bad "script(1) is missing: the progress tests need it (bsdutils)"
fi

# --- docs/examples/shot.mk: per frame (make -j) and per shot, the same PNGs ---
mkdir -p mk
cp shot/f.0001.exr shot/f.0002.exr shot/f.0004.exr mk/
cp shot/f.0006.exr mk/f.0003.exr; cp shot/f.0001.exr mk/f.0005.exr; cp shot/f.0002.exr mk/f.0006.exr
make -s -f "$SRC/docs/examples/shot.mk" -j2 per-frame IN=mk OUT=mk-a > /dev/null 2>&1
make -s -f "$SRC/docs/examples/shot.mk" per-shot IN=mk OUT=mk-b > /dev/null 2>&1
good=1
for i in 1 2 3 4 5 6; do same mk-a/o.000$i.png mk-b/o.000$i.png || good=0; done
check "shot.mk: per-frame and per-shot styles write identical PNGs" \
    bash -c "[ $good = 1 ] && [ -f mk-a/o.0006.png ] && cmp -s mk-a/shot.json mk-b/shot.json"

finish shots
