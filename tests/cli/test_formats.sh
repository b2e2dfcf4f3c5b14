#!/usr/bin/env bash
# Output files as studios write them (docs/formats.md): -d TYPE, --compression
# NAME[:LEVEL], --quality Q on every tool; round trips of every format and
# data type, the compression read back, usage errors, half overflow, and -d
# and --compression on the stream between tools.
#   tests/cli/test_formats.sh BINDIR SOURCEDIR
set -u
BIN=$1
SRC=$2
T=$(mktemp -d /tmp/hdrfilm-formats-XXXXXX)
trap 'rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO

source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# Pixels identical (any difference fails, and so does a size mismatch).
same() { idiff -q -fail 0 -warn 0 "$1" "$2" > /dev/null 2>&1; }
# A tool that passes its input through unchanged (checked first below).
pass() { hdrgamma --colorspace lin_rec709 --to lin_rec709 "$@"; }
# The value of a file's metadata field, from iinfo -v.
field() { iinfo -v "$1" 2>/dev/null | sed -n "s/^ *$2: //p" | head -1; }
# A channel statistic (Min, Max, InfCount, ...) from oiiotool --printstats.
val() { oiiotool "$1" --printstats 2>/dev/null | sed -n "s/^ *Stats $2: //p" | sed 's/ *(float)//; s/ *$//' | head -1; }
mean_err() { idiff -fail 0 -warn 0 "$1" "$2" 2>/dev/null | sed -n 's/^ *Mean error = //p'; }
export -f same pass field val mean_err

# Scene-linear (float, values up to ~50) and display-range ([0,1]) sources.
oiiotool --nosoftwareattrib "$SRC/data/courtyard.exr" --resize 128x64 -d float --compression none \
    -o "$T/lin.exr"
hdrgamma --display sRGB "$T/lin.exr" -o "$T/disp.exr"
check "the pass-through is exact" bash -c "pass '$T/lin.exr' -o '$T/p.exr' && same '$T/lin.exr' '$T/p.exr'"

# --- round trips: every format x data type --------------------------------
# Float: lossless compressions read back exactly; half equals OIIO's own
# float -> half conversion (round to nearest, 11-bit mantissa).
oiiotool --nosoftwareattrib "$T/lin.exr" -d half -o "$T/ref_half.exr"
for c in none rle zip zips piz zip:9; do
    pass "$T/lin.exr" --compression $c -o "$T/f_$c.exr"
    check "exr float $c exact" same "$T/lin.exr" "$T/f_$c.exr"
    check "exr float $c is float" bash -c "iinfo '$T/f_$c.exr' | grep -q 'float openexr'"
    pass "$T/lin.exr" -d half --compression $c -o "$T/h_$c.exr"
    check "exr half $c is half" bash -c "iinfo '$T/h_$c.exr' | grep -q 'half openexr'"
    check "exr half $c is half's rounding" same "$T/ref_half.exr" "$T/h_$c.exr"
done
for t in float; do
    pass "$T/lin.exr" -d $t -o "$T/t_$t.tif"
    oiiotool --nosoftwareattrib "$T/lin.exr" -d $t -o "$T/tref_$t.tif"
    check "tiff $t reads back as OIIO's conversion" same "$T/tref_$t.tif" "$T/t_$t.tif"
    check "tiff $t is $t" bash -c "iinfo '$T/t_$t.tif' | grep -q '$t tiff'"
done
check "tiff float exact" same "$T/lin.exr" "$T/t_float.tif"
pass "$T/lin.exr" -d float -o "$T/x.pfm"
check "pfm float exact" same "$T/lin.exr" "$T/x.pfm"
# Integers, from display values: the value read back is OIIO's quantisation
# of the same float (round(v * (2^bits - 1))), as hdrfilm wrote before.
for spec in png:uint8 png:uint16 tif:uint8 tif:uint16 tif:uint10 tif:uint12 \
            dpx:uint8 dpx:uint10 dpx:uint12 dpx:uint16 ppm:uint8; do
    ext=${spec%%:*} t=${spec#*:}
    pass "$T/disp.exr" -d $t -o "$T/i_$t.$ext"
    oiiotool --nosoftwareattrib "$T/disp.exr" -d $t -o "$T/iref_$t.$ext"
    check "$ext $t round trip" same "$T/iref_$t.$ext" "$T/i_$t.$ext"
done
check "tiff uint10 stores 10 bits" bash -c "[ \"\$(field '$T/i_uint10.tif' oiio:BitsPerSample)\" = 10 ]"
check "dpx uint12 stores 12 bits" bash -c "[ \"\$(field '$T/i_uint12.dpx' oiio:BitsPerSample)\" = 12 ]"
check "png uint16 is 16-bit" bash -c "iinfo '$T/i_uint16.png' | grep -q 'uint16 png'"
# The default types: 8-bit PNG, JPEG, DPX; float EXR and TIFF.
pass "$T/disp.exr" -o "$T/d.png"
check "png default uint8" same "$T/iref_uint8.png" "$T/d.png"
pass "$T/disp.exr" -o "$T/d.dpx"
check "dpx default uint8" same "$T/iref_uint8.dpx" "$T/d.dpx"
# JPEG at quality 90: mean error under 0.02 of full scale on this small,
# detailed image (measured 0.0161; chroma is subsampled), and quality 50 errs more than 90, 90 more than 100.
for q in 50 90 100; do pass "$T/disp.exr" --quality $q -o "$T/q$q.jpg"; done
check "jpeg q90 mean error < 0.02" bash -c "awk -v e=\"\$(mean_err '$T/disp.exr' '$T/q90.jpg')\" 'BEGIN { exit !(e > 0 && e < 0.02) }'"
check "jpeg quality orders the error" bash -c "a=\$(mean_err '$T/disp.exr' '$T/q50.jpg'); b=\$(mean_err '$T/disp.exr' '$T/q90.jpg'); c=\$(mean_err '$T/disp.exr' '$T/q100.jpg'); awk -v a=\$a -v b=\$b -v c=\$c 'BEGIN { exit !(a > b && b > c) }'"
check "jpeg quality changes the size" bash -c "[ \$(stat -c %s '$T/q50.jpg') -lt \$(stat -c %s '$T/q90.jpg') ]"

# --- the compression read back ----------------------------------------------
for c in none rle zip zips piz pxr24 b44 b44a dwaa dwab; do
    pass "$T/lin.exr" -d half --compression $c -o "$T/c_$c.exr"
    check "exr compression $c read back" bash -c "[ \"\$(field '$T/c_$c.exr' compression)\" = '\"$c\"' ]"
done
pass "$T/lin.exr" --compression dwaa:100 -o "$T/dwa100.exr"
check "dwaa level read back" bash -c "[ \"\$(field '$T/dwa100.exr' openexr:dwaCompressionLevel)\" = 100 ]"
for c in none lzw zip; do
    pass "$T/disp.exr" -d uint16 --compression $c -o "$T/c_$c.tif"
    check "tiff compression $c read back" bash -c "[ \"\$(field '$T/c_$c.tif' compression)\" = '\"$c\"' ]"
    check "tiff $c lossless" same "$T/iref_uint16.tif" "$T/c_$c.tif"
done
# PNG stores no level: level 0 (stored) is larger than 9, and both are lossless.
pass "$T/disp.exr" --compression zip:0 -o "$T/l0.png"
pass "$T/disp.exr" --compression 9 -o "$T/l9.png"
check "png level 0 larger than 9" bash -c "[ \$(stat -c %s '$T/l0.png') -gt \$(stat -c %s '$T/l9.png') ]"
check "png levels lossless" bash -c "same '$T/l0.png' '$T/l9.png' && same '$T/l0.png' '$T/iref_uint8.png'"
# zlib's strategies, by OIIO's names: lossless, and on these smooth frames
# smaller than level 1 (bench/formats measures them on the shared HDRIs).
pass "$T/disp.exr" --compression zip:1 -o "$T/l1.png"
for c in rle huffman auto; do
    pass "$T/disp.exr" --compression $c -o "$T/$c.png"
    check "png $c lossless" same "$T/$c.png" "$T/iref_uint8.png"
done
check "png rle smaller than zip:1" bash -c "[ \$(stat -c %s '$T/rle.png') -lt \$(stat -c %s '$T/l1.png') ]"
# The default, rle; hdrdither's when it dithers, auto (rle or huffman for
# each piece of rows), and on a dithered frame with a black letterbox no
# larger than either alone.
pass "$T/disp.exr" -o "$T/def.png"
check "png default is rle" cmp -s "$T/def.png" "$T/rle.png"
oiiotool "$T/disp.exr" --resize 1024x512 --fill:color=0,0,0 1024x128+0+0 --fill:color=0,0,0 1024x128+0+384 \
    -o "$T/lbox.exr" 2> /dev/null
for c in rle huffman auto; do
    hdrdither "$T/lbox.exr" --seed 1 --compression $c -o "$T/lbox_$c.png"
done
check "dithered letterbox: auto no larger than rle or huffman" bash -c "a=\$(stat -c %s '$T/lbox_auto.png'); \
    [ \$a -le \$(stat -c %s '$T/lbox_rle.png') ] && [ \$a -le \$(stat -c %s '$T/lbox_huffman.png') ]"
check "dithered letterbox: auto lossless" same "$T/lbox_auto.png" "$T/lbox_rle.png"
hdrdither "$T/lbox.exr" --seed 1 -o "$T/lbox_def.png"
check "hdrdither's png default is auto" cmp -s "$T/lbox_def.png" "$T/lbox_auto.png"
hdrdither "$T/lbox.exr" --method none -o "$T/lbox_none.png"
hdrdither "$T/lbox.exr" --method none --compression rle -o "$T/lbox_none_rle.png"
check "hdrdither --method none: png default rle" cmp -s "$T/lbox_none.png" "$T/lbox_none_rle.png"
# The defaults: EXR files none (float) and piz (half), TIFF none; the stream
# uncompressed float (below).
pass "$T/lin.exr" -o "$T/def.exr"
check "exr float file default none" bash -c "[ \"\$(field '$T/def.exr' compression)\" = '\"none\"' ]"
pass "$T/lin.exr" -d half -o "$T/defh.exr"
check "exr half file default piz" bash -c "[ \"\$(field '$T/defh.exr' compression)\" = '\"piz\"' ]"
pass "$T/disp.exr" -d uint16 -o "$T/def.tif"
check "tiff default none" bash -c "[ \"\$(field '$T/def.tif' compression)\" = '\"none\"' ]"

# --- usage errors: impossible combinations, nothing written -------------------
X=$T/never
expect_error 2 "^hdrgamma: -d float: PNG holds uint8 or uint16" "$X.png" -- pass "$T/lin.exr" -d float -o "$X.png"
expect_error 2 "^hdrgamma: -d uint10: PNG holds" "$X.png" -- pass "$T/lin.exr" -d uint10 -o "$X.png"
expect_error 2 "^hdrgamma: -d half: JPEG holds uint8" "$X.jpg" -- pass "$T/lin.exr" -d half -o "$X.jpg"
expect_error 2 "^hdrgamma: -d uint8: OpenEXR holds half or float" "$X.exr" -- pass "$T/lin.exr" -d uint8 -o "$X.exr"
expect_error 2 "^hdrgamma: -d uint12: OpenEXR holds" "" -- pass "$T/lin.exr" -d uint12
expect_error 2 "^hdrgamma: -d half: PFM holds float" "$X.pfm" -- pass "$T/lin.exr" -d half -o "$X.pfm"
expect_error 2 "^hdrgamma: -d half: DPX holds" "$X.dpx" -- pass "$T/lin.exr" -d half -o "$X.dpx"
expect_error 2 "^hdrgamma: -d uint16: PNM holds uint8" "$X.ppm" -- pass "$T/disp.exr" -d uint16 -o "$X.ppm"
expect_error 2 "^hdrgamma: -d half: TIFF holds uint8, uint16, uint10, uint12 or float" "$X.tif" -- pass "$T/lin.exr" -d half -o "$X.tif"
expect_error 2 "^hdrgamma: -d float: PNG holds" "" -- pass "$T/lin.exr" -d float --format png
# hdrfilter refuses them before it reads its input (a renderer's stream that
# has not started yet; timeout's 124 if it waited for it).
for o in "-d float -o $X.png" "--compression piz -o $X.png" "-d uint10 -o $T/o.#.png"; do
    expect_error 2 "^hdrfilter: (-d|--compression)" "$X.png" -- bash -c "timeout 20 hdrfilter $o < <(sleep 60 2> /dev/null)"
done
expect_error 2 "^hdrgamma: -d: 'int7' is not half, float, uint8, uint16, uint10 or uint12" "$X.exr" -- pass "$T/lin.exr" -d int7 -o "$X.exr"
expect_error 2 "^hdrgamma: --compression: 'lz4' is not one of OpenEXR's: none, rle, zip\[:1-9\], zips\[:1-9\], piz, pxr24, b44, b44a, dwaa\[:1-100000\] or dwab\[:1-100000\]" "$X.exr" -- pass "$T/lin.exr" --compression lz4 -o "$X.exr"
expect_error 2 "^hdrgamma: --compression: 'zip:12' is not one of OpenEXR's" "$X.exr" -- pass "$T/lin.exr" --compression zip:12 -o "$X.exr"
expect_error 2 "^hdrgamma: --compression: 'piz:3' is not one of OpenEXR's" "$X.exr" -- pass "$T/lin.exr" --compression piz:3 -o "$X.exr"
expect_error 2 "^hdrgamma: --compression: 'zip:x' is not" "$X.exr" -- pass "$T/lin.exr" --compression zip:x -o "$X.exr"
expect_error 2 "^hdrgamma: --compression: 'piz' is not one of PNG's: none, zip\[:0-9\], auto, rle or huffman" "$X.png" -- pass "$T/disp.exr" --compression piz -o "$X.png"
expect_error 2 "^hdrgamma: --compression: 'piz' is not one of TIFF's: none, lzw or zip\[:1-9\]" "$X.tif" -- pass "$T/disp.exr" --compression piz -o "$X.tif"
expect_error 2 "^hdrgamma: --compression: JPEG has no choice of compression \(use --quality\)" "$X.jpg" -- pass "$T/disp.exr" --compression zip -o "$X.jpg"
expect_error 2 "^hdrgamma: --compression: PFM has no choice" "$X.pfm" -- pass "$T/lin.exr" --compression zip -o "$X.pfm"
expect_error 2 "^hdrgamma: --quality is for JPEG files \(.jpg\), not PNG" "$X.png" -- pass "$T/disp.exr" --quality 90 -o "$X.png"
expect_error 2 "^hdrgamma: --quality is for JPEG files \(.jpg\), not OpenEXR" "" -- pass "$T/lin.exr" --quality 90
expect_error 2 "^hdrgamma: --quality: 0 is out of range \[1, 100\]" "$X.jpg" -- pass "$T/disp.exr" --quality 0 -o "$X.jpg"
# A sequence is refused before its first frame is written.
cp "$T/lin.exr" "$T/s.0001.exr"; cp "$T/lin.exr" "$T/s.0002.exr"
expect_error 2 "^hdrgamma: -d float: PNG holds" "$T/o.0001.png" -- pass "$T/s.#.exr" -d float -o "$T/o.#.png"
for tool in hdrbloom hdrtonemap hdrfilter hdrdither; do
    expect_error 2 "^$tool: -d float: PNG holds" "$X.png" -- $tool "$T/disp.exr" -d float -o "$X.png"
    expect_error 2 "^$tool: --compression: 'lz4' is not one of OpenEXR's" "$X.exr" -- $tool "$T/lin.exr" --compression lz4 -o "$X.exr"
done
# hdrdither: -d is the file's depth, --bits the code values it holds.
expect_error 2 "^hdrdither: -d uint8 holds code values up to 255, not 65535" "$X.png" -- hdrdither --bits 16 -d uint8 "$T/disp.exr" -o "$X.png"
expect_error 2 "^hdrdither: -d uint10 holds code values up to 1023, not 4095" "$X.dpx" -- hdrdither --bits 12 -d uint10 "$T/disp.exr" -o "$X.dpx"
# An existing file is left as it was.
echo keep > "$T/kept.png"
expect_error 2 "^hdrgamma: -d half: PNG holds" "" -- pass "$T/lin.exr" -d half -o "$T/kept.png"
check "existing file untouched" bash -c "[ \"\$(cat '$T/kept.png')\" = keep ]"

# --- hdrdither's --bits and -d ----------------------------------------------
hdrdither --seed 7 --bits 10 "$T/disp.exr" -o "$T/b10.dpx"
hdrdither --seed 7 -d uint10 "$T/disp.exr" -o "$T/d10.dpx"
check "-d uint10 is --bits 10 (dpx)" same "$T/b10.dpx" "$T/d10.dpx"
hdrdither -d uint12 "$T/disp.exr" -o "$T/d12.tif"
check "-d uint12 stores 12 bits" bash -c "[ \"\$(field '$T/d12.tif' oiio:BitsPerSample)\" = 12 ]"
hdrdither --seed 7 --bits 10 "$T/disp.exr" -o "$T/b10.png"
hdrdither --seed 7 --bits 10 -d uint16 "$T/disp.exr" -o "$T/b10.tif"
check "--bits 10 -d uint16: q * 65535/1023 in 16 bits, as a PNG" same "$T/b10.png" "$T/b10.tif"
hdrdither --seed 7 "$T/disp.exr" -o "$T/b8.png"
hdrdither --seed 7 -d half "$T/disp.exr" -o "$T/b8.exr"
check "-d half holds q / 255 to half's rounding" bash -c "idiff -q -fail 0.000245 -warn 0.000245 '$T/b8.png' '$T/b8.exr' > /dev/null"
hdrdither --seed 7 --bits 16 -d uint16 "$T/disp.exr" -o "$T/b16a.png"
hdrdither --seed 7 --bits 16 "$T/disp.exr" -o "$T/b16b.png"
check "--bits 16 -d uint16 is --bits 16" cmp -s "$T/b16a.png" "$T/b16b.png"

# --- half overflow: 1e6 with -d half ----------------------------------------
# Little-endian floats 1e6, -1e6, 1.0 and 65504.
big='\000\044\164\111' nbig='\000\044\164\311' one='\000\000\200\077' hmax='\000\340\177\107'
printf "PF\n2 1\n-1.0\n$big$nbig$one$one$hmax$one" > "$T/big.pfm"
err=$(pass "$T/big.pfm" -d half -o "$T/big.exr" 2>&1)
check "1e6: one warning" bash -c "[ \"\$(printf '%s\n' \"$err\" | grep -c 'warning: .*big.pfm: 2 values beyond +-65504, half.s largest, clamped to +-65504')\" = 1 ]"
check "1e6 -> 65504, -1e6 -> -65504" bash -c "[ \"\$(val '$T/big.exr' Max)\" = '65504.000000 65504.000000 1.000000' ] && [ \"\$(val '$T/big.exr' Min)\" = '1.000000 -65504.000000 1.000000' ]"
check "1e6 -> finite" bash -c "[ \"\$(val '$T/big.exr' InfCount)\" = '0 0 0' ]"
pass "$T/big.pfm" -d half --nonfinite black -o "$T/black.exr" 2> /dev/null
check "--nonfinite black: 1e6 -> 0" bash -c "[ \"\$(val '$T/black.exr' Max)\" = '1.000000 65504.000000 1.000000' ] && [ \"\$(val '$T/black.exr' Min)\" = '0.000000 0.000000 1.000000' ]"
pass "$T/big.pfm" -d half --nonfinite keep -o "$T/keep.exr" 2> /dev/null
check "--nonfinite keep: 1e6 -> Inf" bash -c "[ \"\$(val '$T/keep.exr' InfCount)\" = '1 1 0' ]"
expect_error 1 "^hdrgamma: .*big.pfm: 2 values beyond \+-65504, half's largest \(-d half, --nonfinite error\)" "$T/e.exr" -- pass "$T/big.pfm" -d half --nonfinite error -o "$T/e.exr"
expect_error 1 "^hdrgamma: .*big.pfm: 2 values beyond" "" -- bash -c "set -o pipefail; pass '$T/big.pfm' -d half --nonfinite error | cat > /dev/null"
check "float keeps 1e6" bash -c "pass '$T/big.pfm' -o '$T/bigf.exr' && [ \"\$(val '$T/bigf.exr' Max)\" = '1000000.000000 65504.000000 1.000000' ]"

# --- -d and --compression on the stream ---------------------------------------
pass "$T/lin.exr" > "$T/float.stream"
pass "$T/lin.exr" -d half > "$T/half.stream"
check "stream default: float, uncompressed" bash -c "[ \"\$(field '$T/float.stream' compression)\" = '\"none\"' ] && iinfo '$T/float.stream' | grep -q 'float openexr'"
check "-d half stream is half the bytes" bash -c "f=\$(stat -c %s '$T/float.stream'); h=\$(stat -c %s '$T/half.stream'); [ \$((h * 2)) -le \$((f + 4096)) ] && [ \$((h * 2)) -ge \$((f - 4096)) ]"
check "-d half stream read by the next tool" bash -c "pass - < '$T/half.stream' -o '$T/from_half.exr' && same '$T/ref_half.exr' '$T/from_half.exr'"
check "--compression piz stream read by the next tool" bash -c "pass '$T/lin.exr' --compression piz | tee '$T/piz.stream' | pass -o '$T/from_piz.exr' && [ \"\$(field '$T/piz.stream' compression)\" = '\"piz\"' ] && same '$T/lin.exr' '$T/from_piz.exr'"
check "-d half --compression zip, two frames, through a tone mapper" bash -c "pass '$T/s.#.exr' -d half --compression zip | hdrtonemap --op reinhard02 -o '$T/tm.#.exr' && pass '$T/s.#.exr' -d half | hdrtonemap --op reinhard02 -o '$T/tm2.#.exr' && same '$T/tm.0001.exr' '$T/tm2.0001.exr' && same '$T/tm.0002.exr' '$T/tm2.0002.exr'"
check "--format tiff -d uint16 on stdout" bash -c "pass '$T/disp.exr' --format tiff -d uint16 > '$T/so.tif' && same '$T/iref_uint16.tif' '$T/so.tif'"

finish test_formats
