#!/usr/bin/env bash
# Channels as renders have them (README, "channels"; lib/channels.h):
# luminance-only images through the whole chain, display formats keeping
# colour and alpha only (one warning), data channels (Z, AOV layers)
# passed through every tool bit for bit, --layer, and the error for an
# image without colour channels.
#   tests/cli/test_channels.sh BINDIR SOURCEDIR
set -u
BIN=$1
SRC=$2
T=$(mktemp -d /tmp/hdrfilm-channels-XXXXXX)
trap 'rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO

source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# Pixels identical (any difference fails, and so does a size mismatch).
same() { idiff -q -fail 0 -warn 0 "$1" "$2" > /dev/null 2>&1; }
# Pixels within $3 of each other everywhere.
near() { idiff -q -fail "$3" -warn "$3" "$1" "$2" > /dev/null 2>&1; }
# The channels of an image, comma-separated.
chans() { iinfo -v "$1" 2>/dev/null | sed -n 's/^ *channel list: //p' | tr -d ' '; }
# Channels $2 (oiiotool --ch) of $1 into $3, uncompressed float.
pick() { oiiotool "$1" --ch "$2" -d float --compression none -o "$3"; }
stderr_lines() { grep -c . "$1"; }
differ() { ! near "$@"; }

# mk ARGS... -o FILE: oiiotool, writing uncompressed float (DWAB, the
# source's compression, is lossy: a copy would not be the same pixels).
mk() { oiiotool --nosoftwareattrib "${@:1:$#-2}" -d float --compression none "${@: -2}"; }
mk "$SRC/data/courtyard.exr" --resize 96x48 -o "$T/rgb.exr"
# Y = pbrt's luminance of rgb; grey = (Y, Y, Y).
mk "$T/rgb.exr" --chsum:weight=0.212671,0.715160,0.072169 --chnames Y -o "$T/y.exr"
mk "$T/y.exr" --ch R=Y,G=Y,B=Y -o "$T/grey.exr"
mk "$T/rgb.exr" --ch R,G,B,A=0.75 -o "$T/rgba.exr"
# Depth: a ramp, so a channel moved or scaled would show.
mk "$T/y.exr" --mulc 0.37 --addc 2.5 --chnames Z -o "$T/z.exr"
mk "$T/rgb.exr" "$T/z.exr" --chappend -o "$T/rgbz.exr"
mk "$T/rgba.exr" "$T/z.exr" --chappend -o "$T/rgbaz.exr"
# AOVs as a renderer writes them: R, G, B, A, Z, diffuse.R, diffuse.G, diffuse.B.
mk "$T/rgb.exr" --mulc 0.5 --ch diffuse.R=B,diffuse.G=R,diffuse.B=G -o "$T/diffuse.exr"
mk "$T/rgbaz.exr" "$T/diffuse.exr" --chappend -o "$T/aov.exr"
mk "$T/diffuse.exr" --chnames R,G,B -o "$T/diffuse_rgb.exr"
check "the AOV image" test "$(chans "$T/aov.exr")" = "R,G,B,A,Z,diffuse.R,diffuse.G,diffuse.B"

# ---- a luminance-only image, through the whole chain
chain() { hdrbloom --radius 0.05 --weight 0.1 "$1" | hdrtonemap | hdrgamma "${@:3}" \
              | hdrdither --method none -o "$2"; }
mkdir -p "$T/a" "$T/b" "$T/c"
check "Y image: the chain runs" chain "$T/y.exr" "$T/a/o.png"
check "Y image: an RGB PNG" test "$(chans "$T/a/o.png")" = "R,G,B"
chain "$T/grey.exr" "$T/b/o.png"
check "Y image: the PNG of its grey (R = G = B = Y), to one code" near "$T/a/o.png" "$T/b/o.png" 0.0040
pick "$T/a/o.png" R "$T/a/r.exr"; pick "$T/a/o.png" G "$T/a/g.exr"; pick "$T/a/o.png" B "$T/a/b.exr"
check "Y image: R = G = B, to one code" near "$T/a/r.exr" "$T/a/g.exr" 0.0040
check "Y image: B = G, to one code" near "$T/a/b.exr" "$T/a/g.exr" 0.0040
check "Y image --grey: a one-channel PNG" chain "$T/y.exr" "$T/c/o.png" --grey
check "--grey: one channel" test "$(iinfo "$T/c/o.png" | grep -c '1 channel')" = 1
hdrgamma --grey "$T/y.exr" -o "$T/g.hdr"
check "--grey to HDR (RGB only): three channels" test "$(chans "$T/g.hdr")" = "R,G,B"
pick "$T/b/o.png" G "$T/b/g.exr"
check "--grey: the grey's G" near "$T/c/o.png" "$T/b/g.exr" 0.0040
# Tone mapping: the same statistics and operator as its grey.
for op in reinhard02 maxwhite drago03 durand02 highcontrast; do
    hdrtonemap --op $op "$T/y.exr" -o "$T/ty.exr" 2> /dev/null
    hdrtonemap --op $op "$T/grey.exr" -o "$T/tg.exr" 2> /dev/null
    pick "$T/tg.exr" G "$T/tg1.exr"
    check "hdrtonemap --op $op: Y as its grey" near "$T/ty.exr" "$T/tg1.exr" 0.0001
done
# Dither: Y quantized to code values (the EXR holds q / 255, as the PNG does).
mk "$T/y.exr" --mulc 0.01 -o "$T/y01.exr"
hdrdither --seed 1 "$T/y01.exr" -o "$T/dy.exr"
hdrdither --seed 1 "$T/y01.exr" -o "$T/dy.png"
check "hdrdither: Y stays one channel" test "$(chans "$T/dy.exr")" = "Y"
check "hdrdither: Y quantized, as its PNG" near "$T/dy.exr" "$T/dy.png" 0.000001
check "hdrdither: Y changed" differ "$T/dy.exr" "$T/y01.exr" 0.000001

# ---- display formats: colour and alpha only, with one warning
mkdir -p "$T/rgb" "$T/rgbz" "$T/rgba" "$T/rgbaz"
for f in rgb rgbz rgba rgbaz; do
    hdrtonemap "$T/$f.exr" | hdrgamma | hdrdither -o "$T/$f/o.png" 2> "$T/$f/err"
done
check "RGBZ to PNG: RGB, no alpha" test "$(chans "$T/rgbz/o.png")" = "R,G,B"
check "RGBZ to PNG: the RGB image's pixels" same "$T/rgbz/o.png" "$T/rgb/o.png"
check "RGBZ to PNG: one warning" test "$(stderr_lines "$T/rgbz/err")" = 1
check "RGBZ to PNG: it names Z" grep -q "o.png: PNG keeps colour and alpha only: dropped Z" "$T/rgbz/err"
check "RGBAZ to PNG: RGBA" test "$(chans "$T/rgbaz/o.png")" = "R,G,B,A"
check "RGBAZ to PNG: the RGBA image's pixels, its real alpha" same "$T/rgbaz/o.png" "$T/rgba/o.png"
# Alpha is quantized (and dithered, as it always was): its mean stays 0.75.
check "RGBAZ to PNG: alpha 0.75" awk -v m="$(oiiotool "$T/rgbaz/o.png" --ch A --printstats | sed -n 's/^ *Stats Avg: \([0-9.]*\).*/\1/p')" \
    'BEGIN { exit !(m > 0.749 && m < 0.751) }'

check "RGBA to PNG: no warning" test ! -s "$T/rgba/err"
# Radiance HDR, PNM and PFM hold colour alone: RGBA and RGBAZ go as RGB,
# the colour as the tools hold it (associated with alpha: over black), with
# one warning naming the file and what it dropped.
for x in hdr ppm pfm; do
    f=$(echo $x | tr a-z A-Z); [ $x = ppm ] && f=PNM
    for src in rgba rgbaz; do
        hdrgamma --to lin_rec709 "$T/$src.exr" -o "$T/$src/o.$x" 2> "$T/$src/err.$x"
        check "${src^^} to $x: RGB" test "$(chans "$T/$src/o.$x")" = "R,G,B"
        check "${src^^} to $x: one warning, naming the file" bash -c \
            "[ \$(grep -c . '$T/$src/err.$x') = 1 ] && grep -q '$T/$src/o.$x: $f keeps colour only: dropped .*A' '$T/$src/err.$x'"
    done
    hdrgamma --to lin_rec709 "$T/rgb.exr" -o "$T/rgb/o.$x"
    check "RGBA to $x: the colour as the RGBA image holds it (over black)" same "$T/rgba/o.$x" "$T/rgb/o.$x"
done
hdrgamma "$T/aov.exr" -v -o "$T/v.png" 2> "$T/verr"
check "-v lists what is dropped" grep -q "v.png: data channels dropped: Z, diffuse.R, diffuse.G, diffuse.B" "$T/verr"
hdrgamma "$T/aov.exr" | hdrdither -o "$T/aov.jpg" 2> /dev/null
check "JPEG: colour only" test "$(chans "$T/aov.jpg")" = "R,G,B"
hdrgamma "$T/rgbz.exr" | hdrdither --bits 10 -o "$T/o.dpx" 2> /dev/null
check "DPX: colour only" test "$(chans "$T/o.dpx")" = "R,G,B"
# TIFF: integer ones keep colour and alpha, unless --keep-channels; float ones all.
hdrgamma "$T/rgbaz.exr" | hdrdither -o "$T/o8.tif" 2> "$T/terr"
check "8-bit TIFF: RGBA" test "$(chans "$T/o8.tif")" = "R,G,B,A"
check "8-bit TIFF: the warning names --keep-channels" grep -q "keep-channels" "$T/terr"
hdrgamma "$T/rgbaz.exr" | hdrdither --keep-channels -o "$T/k8.tif" 2> "$T/kerr"
# (TIFF keeps no channel names: the fifth is read back as channel4.)
check "--keep-channels: the TIFF has Z" test "$(chans "$T/k8.tif")" = "R,G,B,A,channel4"
check "--keep-channels: no warning" test ! -s "$T/kerr"
hdrgamma "$T/rgbaz.exr" -o "$T/f.tif" 2> "$T/ferr"
check "float TIFF: every channel" test "$(chans "$T/f.tif")" = "R,G,B,A,channel4"
pick "$T/f.tif" 4 "$T/fz.exr"
pick "$T/rgbaz.exr" Z "$T/z1.exr"
check "float TIFF: Z untouched" same "$T/fz.exr" "$T/z1.exr"
hdrgamma "$T/rgbz.exr" -o "$T/o.exr"
check "EXR: every channel" test "$(chans "$T/o.exr")" = "R,G,B,Z"

# ---- AOVs: every tool passes the data channels through bit for bit
pick "$T/aov.exr" Z,diffuse.R,diffuse.G,diffuse.B "$T/data.exr"
run_tool() {  # run_tool NAME OUT: the tool on aov.exr
    case $1 in
    hdrbloom) hdrbloom --radius 0.1 "$T/aov.exr" -o "$2" ;;
    hdrtonemap) hdrtonemap --op durand02 "$T/aov.exr" -o "$2" ;;
    hdrgamma) hdrgamma "$T/aov.exr" -o "$2" ;;
    hdrdither) hdrdither "$T/aov.exr" -o "$2" ;;
    chain) hdrbloom "$T/aov.exr" | hdrtonemap | hdrgamma | hdrdither -o "$2" ;;
    esac
}
for t in hdrbloom hdrtonemap hdrgamma hdrdither chain; do
    run_tool $t "$T/aov_$t.exr"
    check "$t: the AOV channels in order" test "$(chans "$T/aov_$t.exr")" = "R,G,B,A,Z,diffuse.R,diffuse.G,diffuse.B"
    pick "$T/aov_$t.exr" Z,diffuse.R,diffuse.G,diffuse.B "$T/data_$t.exr"
    check "$t: data channels bit-identical" same "$T/data_$t.exr" "$T/data.exr"
done
# ... and maps the colour as it maps an RGBA image.
hdrtonemap --op durand02 "$T/rgba.exr" -o "$T/rgba_t.exr"
pick "$T/aov_hdrtonemap.exr" R,G,B,A "$T/aov_t.exr"
check "hdrtonemap: AOV colour as the RGBA image's" same "$T/aov_t.exr" "$T/rgba_t.exr"

# ---- --layer: the layer is the colour, everything else data
hdrtonemap --layer diffuse "$T/aov.exr" -o "$T/l.exr"
check "--layer: the channels in order" test "$(chans "$T/l.exr")" = "R,G,B,A,Z,diffuse.R,diffuse.G,diffuse.B"
hdrtonemap "$T/diffuse_rgb.exr" -o "$T/dt.exr"
pick "$T/l.exr" diffuse.R,diffuse.G,diffuse.B "$T/l3.exr"
mk "$T/dt.exr" --chnames diffuse.R,diffuse.G,diffuse.B -o "$T/dt3.exr"
check "--layer diffuse maps the layer as an RGB image" same "$T/l3.exr" "$T/dt3.exr"
pick "$T/l.exr" R,G,B,A,Z "$T/l5.exr"
pick "$T/aov.exr" R,G,B,A,Z "$T/a5.exr"
check "--layer diffuse: the rest untouched" same "$T/l5.exr" "$T/a5.exr"
mkdir -p "$T/la" "$T/lb"
hdrtonemap --layer diffuse "$T/aov.exr" | hdrgamma --layer diffuse | hdrdither --layer diffuse -o "$T/la/o.png" 2> /dev/null
hdrtonemap "$T/diffuse_rgb.exr" | hdrgamma | hdrdither -o "$T/lb/o.png"
check "--layer diffuse to PNG: the layer's picture" same "$T/la/o.png" "$T/lb/o.png"

# ---- hdrfilter: data channels filtered as any channel, but neither clamped
# at 0 nor premultiplied by alpha; an image's colour, premultiplied already,
# is not multiplied again.  Constant R, G, B, A, Z with a negative depth:
oiiotool --pattern constant:color=0.4,0.3,0.2,0.5,-7.25 40x20 5 --chnames R,G,B,A,Z -d float \
    --compression none -o "$T/const5.exr"
hdrfilter --filter box "$T/const5.exr" -o "$T/f1.exr"
check "hdrfilter image, same size, box: every channel as it was" same "$T/f1.exr" "$T/const5.exr"
hdrfilter --filter mitchell --resolution 20x10 "$T/const5.exr" -o "$T/f2.exr"
oiiotool --pattern constant:color=0.4,0.3,0.2,0.5,-7.25 20x10 5 --chnames R,G,B,A,Z -d float -o "$T/const5h.exr"
check "hdrfilter image 2:1: colour, alpha and depth kept" near "$T/f2.exr" "$T/const5h.exr" 1e-5
# A sample stream (the renderer's colour, not premultiplied): the colour is
# premultiplied by alpha (pbrt), the depth neither clamped nor scaled.
{ printf 'HDRSAMPLES 1\nresolution 4 2\nchannels R G B A Z\nend\n'
  for y in 0.5 1.5; do for x in 0.5 1.5 2.5 3.5; do echo "$x $y 0.4 0.3 0.2 0.5 -7.25"; done; done; } > "$T/s5.txt"
hdrfilter --filter box "$T/s5.txt" -o "$T/fs.exr"
oiiotool --pattern constant:color=0.2,0.15,0.1,0.5,-7.25 4x2 5 --chnames R,G,B,A,Z -d float -o "$T/fs_want.exr"
check "hdrfilter samples: colour premultiplied, depth kept" near "$T/fs.exr" "$T/fs_want.exr" 1e-6

# --grey on a colour image: one warning, and the colour image as without it.
hdrgamma "$T/rgb.exr" -o "$T/g_plain.exr"
hdrgamma --grey "$T/rgb.exr" -o "$T/g_grey.exr" 2> "$T/grey_warn.txt"
check "--grey on a colour image: one warning" test "$(grep -c 'grey is for luminance images' "$T/grey_warn.txt")" = 1
check "--grey on a colour image: written as colour" same "$T/g_plain.exr" "$T/g_grey.exr"

# ---- no colour channels: one clear error, exit 1, nothing written
for t in hdrtonemap hdrbloom hdrgamma hdrdither hdrfilter; do
    expect_error 1 "^$t: .*z.exr: no colour channels \(R, G, B or Y\): it has Z$" "$T/zo.png" \
        -- $t "$T/z.exr" -o "$T/zo.png"
done
expect_error 1 "no layer 'specular' with colour channels .*: it has R, G, B, A, Z, diffuse.R" "$T/so.exr" \
    -- hdrtonemap --layer specular "$T/aov.exr" -o "$T/so.exr"
pick "$T/aov.exr" Z,diffuse.R,diffuse.G,diffuse.B "$T/nocolour.exr"
expect_error 1 "it has Z, diffuse.R, diffuse.G, diffuse.B \(--layer NAME picks one of its layers: diffuse\)" "" \
    -- hdrgamma "$T/nocolour.exr" -o "$T/x.exr"

finish test_channels
