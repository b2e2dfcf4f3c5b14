#!/usr/bin/env bash
# hdrtonemap as a user runs it: out-of-gamut pixels (Yr <= 0) under every
# operator, and --stats-in refusing statistics files whose members
# contradict each other (hand-edited) while reading every file the tool
# writes (docs/tonemap.md).
#   tests/cli/test_tonemap.sh BINDIR SOURCEDIR
set -u
BIN=$(cd "$1" && pwd)
SRC=$(cd "$2" && pwd)
IMG=$SRC/data/courtyard.exr
T=$(mktemp -d /tmp/hdrfilm-tonemap-XXXXXX)
trap 'rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO
cd "$T"

source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# --- a pixel of RGB (0.5, -0.2, 0) among greys, and a sun -------------------
oiiotool --pattern fill:left=0.1,0.1,0.1:right=2,2,2 64x32 3 -d float \
    --box:color=0.5,-0.2,0:fill=1 10,10,10,10 --box:color=5000,5000,5000:fill=1 40,5,41,6 -o oog.exr
# The largest |channel| of the pixel, against the operator's own maximum.
peak() { oiiotool --dumpdata "$1" | awk -v want="Pixel ($2, $3):" 'index($0, want) {
    m = 0; for (i = 4; i <= NF; ++i) { v = $i < 0 ? -$i : $i; if (v > m) m = v }; print m }'; }
for op in maxwhite highcontrast reinhard02 reinhard02-local drago03 durand02 ward97; do
    hdrtonemap --op $op oog.exr -o "oog.$op.exr"
    p=$(peak "oog.$op.exr" 10 10); n=$(peak "oog.$op.exr" 11 10)
    check "$op: the out-of-gamut pixel ($p) within twice its neighbour's value ($n)" \
        awk -v p="$p" -v n="$n" 'BEGIN { exit !(p <= 2 * n) }'
done

# --- statistics files ----------------------------------------------------------
oiiotool "$IMG" --resize 128x64 -d float -o a.exr
oiiotool "$IMG" --resize 96x48 --mulc 3 -d float -o b.exr
hdrtonemap a.exr --stats-out st.json
# What the tool writes, it reads: a frame's, per-frame files of a pattern,
# a run's merged, files merged without an image.
mkdir -p seq && cp a.exr seq/f.1.exr && cp b.exr seq/f.2.exr && cp oog.exr seq/f.3.exr
hdrtonemap 'seq/f.@.exr' --stats-out 'seq/st.@.json'
hdrtonemap 'seq/f.@.exr' --stats-out run.json
hdrtonemap --stats-in 'seq/st.@.json' --stats-out merged.json
for f in st.json seq/st.1.json seq/st.2.json seq/st.3.json run.json merged.json; do
    check "--stats-in reads the tool's own $f" hdrtonemap --op ward97 a.exr --stats-in "$f" -o in.exr
done

# Edited files: exit 1, one line naming the file and what is inconsistent,
# no image written.
edit() {  # edit NAME SED-EXPRESSION: st.json edited into NAME.json
    sed -E "$2" st.json > "$1.json"
    cmp -s st.json "$1.json" && bad "edit $1 changed nothing"
}
edit count  's/"count": [0-9]+/"count": 5/'
edit big    's/"log_sum": [^,]+/"log_sum": 1e300/'
edit small  's/"log_sum": [^,]+/"log_sum": -1e300/'
edit minmax 's/"min": [^,]+/"min": 1e9/; s/"max": [^,]+/"max": 1/'
edit max    's/"max": [^,]+/"max": 1e9/'
edit zeros  's/"zeros": [0-9]+/"zeros": 999999999/'
for c in "count:the histogram and 'zeros' hold [0-9]+ pixels, 'count' says 5" \
         "big:'log_sum' / 'count' = .* is not a mean of ln" "small:'log_sum' / 'count' = .* is not a mean of ln" \
         "minmax:'min' \(1000000000\) exceeds 'max' \(1\)" "max:'max' \(1000000000\) is not in the histogram's highest" \
         "zeros:the histogram and 'zeros' hold [0-9]+ pixels, 'count' says [0-9]+"; do
    name=${c%%:*} why=${c#*:}
    for op in reinhard02 contrast reinhard02-local drago03 ward97; do
        expect_error 1 "^hdrtonemap: $name.json: inconsistent statistics: $why" "o.$name.exr" -- \
            hdrtonemap --op $op a.exr --stats-in "$name.json" -o "o.$name.exr"
    done
    expect_error 1 "^hdrtonemap: $name.json: inconsistent statistics" "m.$name.json" -- \
        hdrtonemap --stats-in st.json "$name.json" --stats-out "m.$name.json"
done

finish tonemap
