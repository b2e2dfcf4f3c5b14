#!/usr/bin/env bash
# --max-memory as a user meets it: a frame whose work would not fit is
# refused in one line giving the memory it needs, exit 1, before the work
# allocates anything, and nothing is written.
#   tests/cli/test_scale.sh BINDIR SOURCEDIR
set -u
BIN=$1
SRC=$2
IMG=$SRC/data/courtyard.exr  # 1024x512, 3 channels: 6 MiB as float
T=$(mktemp -d /tmp/hdrfilm-scale-XXXXXX)
trap 'rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO

source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
# peak COMMAND: its peak resident memory, KiB.
peak() { /usr/bin/time -f %M -o "$T/mem" bash -c "exec $*" > /dev/null 2>&1; tail -1 "$T/mem"; }

# --- usage -------------------------------------------------------------------
for tool in hdrgamma hdrdither hdrtonemap hdrbloom hdrfilter; do
    check "$tool --help names --max-memory" bash -c "$tool --help | grep -q -- '--max-memory SIZE'"
    expect_error 2 "^$tool: --max-memory: 'lots' is not a size" "" -- $tool --max-memory lots "$IMG"
    expect_error 2 "^$tool: --max-memory: '-4G' is not a size" "" -- $tool --max-memory -4G "$IMG"
done

# --- the frame itself over the limit: every tool, before reading its pixels --
# Each weighs the frame times the copies its work holds (docs/scale.md).
expect_error 1 "^hdrbloom: $IMG: needs 6 MiB for a 1024x512 frame of 3 channels as float, more than --max-memory 4 MiB$" \
    "$T/o.exr" -- hdrbloom --max-memory 4M "$IMG" -o "$T/o.exr"
for tool in hdrgamma hdrdither hdrtonemap; do
    expect_error 1 "^$tool: $IMG: needs 12 MiB for 2 copies of a 1024x512 frame of 3 channels as float, more than --max-memory 8 MiB$" \
        "$T/o.exr" -- $tool --max-memory 8M "$IMG" -o "$T/o.exr"
    check "$tool completes within --max-memory 12M" bash -c "$tool --max-memory 12M '$IMG' > /dev/null"
done
expect_error 1 "^hdrgamma: -: needs 12 MiB for 2 copies of a 1024x512 frame" "" -- bash -c "hdrgamma --max-memory 4M < '$IMG' > /dev/null"
# A stream's frame is weighed from its header, before its data is read:
# given only the header and 100 kB, the limit is the answer, not the missing
# data (the first frame's place goes without saying, as for any error in
# it); a frame 2 over the limit comes after frame 1, written whole.
oiiotool --pattern constant:color=0.5,0.25,1 2048x2048 3 -d float --compression none -o "$T/raw.exr"
head -c 100000 "$T/raw.exr" > "$T/head.exr"
printf 'PF\n2048 2048\n-1.0\n' > "$T/head.pfm"
for f in raw.exr head.exr head.pfm; do
    expect_error 1 "^hdrgamma: -: needs 96 MiB for 2 copies of a 2048x2048 frame of 3 channels as float, more than --max-memory 64 MiB$" \
        "" -- bash -c "hdrgamma --max-memory 64M < '$T/$f' > /dev/null"
done
expect_error 1 "^hdrgamma: -: frame 2 \\(byte $(stat -c %s "$IMG")\\): needs 96 MiB for 2 copies of a 2048x2048 frame" \
    "" -- bash -c "cat '$IMG' '$T/raw.exr' | hdrgamma --max-memory 64M > '$T/s.exr'"
hdrgamma "$IMG" > "$T/one.exr"
check "frame 1 before the refused frame 2 is written whole" cmp -s "$T/s.exr" "$T/one.exr"
refused=$(peak hdrgamma --max-memory 64M "< '$T/raw.exr'")
done_kib=$(peak hdrgamma "< '$T/raw.exr'")
check "refused stream frame's peak $refused KiB < run's $done_kib KiB - 80 MiB" test "$refused" -lt $((done_kib - 80 * 1024))
# The local operators hold more than the global ones.
for op in highcontrast reinhard02-local; do
    expect_error 1 "^hdrtonemap: $IMG: needs 24 MiB for 4 copies of a 1024x512 frame" "$T/o.exr" -- \
        hdrtonemap --op $op --max-memory 20M "$IMG" -o "$T/o.exr"
done
expect_error 1 "^hdrtonemap: $IMG: needs 18 MiB for 3 copies of a 1024x512 frame" "$T/o.exr" -- \
    hdrtonemap --op durand02 --max-memory 16M "$IMG" -o "$T/o.exr"
check "hdrtonemap reinhard02 completes within --max-memory 20M" bash -c "hdrtonemap --max-memory 20M '$IMG' > /dev/null"

# --- hdrbloom's work over the limit: each method weighs its own --------------
# The frame fits (6 MiB); S and the glow alone are 12 MiB more.
for m in direct fft fast auto; do
    expect_error 1 "^hdrbloom: $IMG: bloom: needs [0-9.]+ MiB for a 1024x512 frame by $m, more than --max-memory 16 MiB$" \
        "$T/o.exr" -- hdrbloom --method $m --max-memory 16M "$IMG" -o "$T/o.exr"
done
# An existing output is left as it was.
hdrgamma "$IMG" -o "$T/keep.exr"
before=$(md5sum < "$T/keep.exr")
expect_error 1 "^hdrbloom: .*more than --max-memory 16 MiB$" "" -- hdrbloom --max-memory 16M "$IMG" -o "$T/keep.exr"
check "refused run leaves the existing output" test "$(md5sum < "$T/keep.exr")" = "$before"
# Refused before the work allocates: its peak memory stays below what the
# same run needs.  A 2048x2048 frame (48 MiB): S and fft's buffers are
# 48 + 40 MiB more.
oiiotool --pattern constant:color=0.5,0.25,1 2048x2048 3 -d float -o "$T/big.exr"
expect_error 1 "^hdrbloom: $T/big.exr: bloom: needs 1[0-9][0-9] MiB for a 2048x2048 frame by fft, more than --max-memory 100 MiB$" \
    "" -- hdrbloom --method fft --max-memory 100M "$T/big.exr"
refused=$(peak hdrbloom --method fft --max-memory 100M "'$T/big.exr'")
done_kib=$(peak hdrbloom --method fft "'$T/big.exr'")
check "refused peak $refused KiB < run's $done_kib KiB - 64 MiB" test "$refused" -lt $((done_kib - 64 * 1024))
# Enough memory: the same run completes, the result as without a limit.
hdrbloom --method fft "$IMG" > "$T/a.exr"
check "hdrbloom completes within --max-memory 1G" bash -c "hdrbloom --method fft --max-memory 1G '$IMG' > '$T/b.exr'"
check "the limit leaves the result as it was" cmp -s "$T/a.exr" "$T/b.exr"

# --- hdrfilter's film ----------------------------------------------------------
printf 'HDRSAMPLES 1\nresolution 4096 4096\nchannels R G B\nsamples 1\nend\n1 1 1 1 1\n' > "$T/s.txt"
expect_error 1 "^hdrfilter: $T/s.txt: needs [0-9.]+ MiB for a 4096x4096 film of 3 channels, more than --max-memory 64 MiB$" \
    "$T/o.exr" -- hdrfilter --max-memory 64M "$T/s.txt" -o "$T/o.exr"
check "hdrfilter fits in the default limit" bash -c "hdrfilter '$T/s.txt' > /dev/null"

finish test_scale
