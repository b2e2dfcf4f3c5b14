#!/usr/bin/env bash
# The tools as a user runs them: pipes, files, formats, bad input, exit codes.
#   tests/cli/test_tools.sh BINDIR SOURCEDIR
set -u
BIN=$1
SRC=$2
IMG=$SRC/data/courtyard.exr
T=$(mktemp -d /tmp/hdrfilm-cli-XXXXXX)
trap 'rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO

source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

no_temporaries() { ! ls -A "$1" | grep -q '^\.'; }

# --- help, version, usage errors -------------------------------------------
for tool in hdrgamma hdrdither hdrtonemap hdrbloom hdrfilter; do
    check "$tool --help" bash -c "$tool --help | grep -q 'Example:' && $tool --help | grep -q '|'"
    check "$tool --version" bash -c "$tool --version | grep -qE '^$tool \(hdrfilm\) [0-9]+\.[0-9]+'"
    expect_error 2 "^$tool: Invalid option \"--bogus\"" "" -- $tool --bogus
    expect_error 2 "^$tool: --threads: 'abc' is not a whole number" "" -- $tool --threads abc "$IMG"
    expect_error 1 "^$tool: a.exr: no such file \\(frame 1 of 2\\)" "" -- $tool a.exr b.exr
    expect_error 2 "^$tool: --nonfinite: 'maybe'" "" -- $tool --nonfinite maybe "$IMG"
    # An output name no writer knows: refused before the input is read.
    expect_error 2 "^$tool: $T/o.xyz: cannot tell the output format from the name" "$T/o.xyz" -- \
        $tool "$T/no-such-input.exr" -o "$T/o.xyz"
    # --format names standard output's format: one that contradicts -o's name
    # is refused, before reading, rather than silently not applied.
    expect_error 2 "^$tool: --format png contradicts -o $T/o.exr " "$T/o.exr" -- \
        $tool --format png "$T/no-such-input.exr" -o "$T/o.exr"
    expect_error 2 "^$tool: --format tiff contradicts -o $T/o.#.exr " "" -- \
        $tool --format tif "$T/no-such-input.exr" -o "$T/o.#.exr"
    # A colour space the config lacks is a usage error, before reading.
    expect_error 2 "^$tool: [^:]*config.ocio: unknown colour space 'nope' \(--colorspace\)" "" -- \
        $tool --colorspace nope "$T/no-such-input.exr"
done
for tool in hdrgamma hdrfilter; do
    expect_error 2 "^$tool: [^:]*config.ocio: unknown colour space 'nope' \(--to\)" "" -- $tool --to nope "$T/no-such-input.exr"
done
check "--colorspace takes an alias or a role" bash -c "hdrdither --colorspace scene_linear '$IMG' -o '$T/role.png'"
check "--format that agrees with -o's name" bash -c "hdrgamma --format jpg '$IMG' -o '$T/agree.jpeg' && iinfo '$T/agree.jpeg' | grep -q jpeg"
expect_error 2 "^hdrgamma: --gamut: 'wide' is not" "" -- hdrgamma --gamut wide "$IMG"
expect_error 2 "^hdrgamma: --gamma: 0 is out of range" "" -- hdrgamma --gamma 0 "$IMG"
expect_error 2 "^hdrdither: --bits: 9 is not 8, 10, 12 or 16" "" -- hdrdither --bits 9 "$IMG"
expect_error 2 "^hdrdither: JPEG holds 8 bits" "$T/x.jpg" -- hdrdither --bits 16 "$IMG" -o "$T/x.jpg"

# --- the pipeline, through real pipes -------------------------------------
check "pipeline to png" bash -c "hdrgamma '$IMG' --display sRGB | hdrdither --bits 8 -o '$T/demo.png'"
check "png is 8-bit 1024x512" bash -c "iinfo '$T/demo.png' | grep -q '1024 x  512, 3 channel, uint8 png'"
check "stdout is a valid float EXR" bash -c "hdrgamma '$IMG' > '$T/s.exr' && iinfo -v '$T/s.exr' | grep -q 'float openexr' && iinfo -v '$T/s.exr' | grep -q 'compression: \"none\"'"
check "file and stdout give the same pixels" bash -c "hdrgamma '$IMG' -o '$T/f.exr' && idiff -q -a '$T/s.exr' '$T/f.exr' >/dev/null"
check "exr through stdin" bash -c "hdrgamma - < '$IMG' -o '$T/stdin.exr' && idiff -q -a '$T/f.exr' '$T/stdin.exr' >/dev/null"
# The colour-space tag travels with the stream: 709 -> 2020 -> 709 is the identity.
check "colour-space tag survives a pipe" bash -c "hdrgamma --to lin_rec2020 '$IMG' | hdrgamma --to lin_rec709 -o '$T/back.exr' && idiff -q -fail 1e-5 -failpercent 0 '$IMG' '$T/back.exr' >/dev/null"
check "tag is written into the EXR" bash -c "hdrgamma --to ACEScg '$IMG' | iinfo -v - 2>/dev/null | grep -q 'ACEScg' || (hdrgamma --to ACEScg '$IMG' > '$T/acescg.exr' && iinfo -v '$T/acescg.exr' | grep -q 'hdrfilm:ColorSpace: \"ACEScg\"')"
check "pfm to stdout" bash -c "hdrgamma --format pfm '$IMG' 2>/dev/null | head -c 3 | grep -q '^PF'"
check "pfm in through a pipe" bash -c "hdrgamma --format pfm --to lin_rec709 '$IMG' | hdrgamma --to lin_rec709 -o '$T/p.exr' && idiff -q -a '$IMG' '$T/p.exr' >/dev/null"
check "hdr file in" bash -c "hdrgamma --format hdr --to lin_rec709 '$IMG' > '$T/x.hdr' && hdrgamma '$T/x.hdr' | hdrdither -o '$T/x.png'"
check "dither stdout is png" bash -c "hdrgamma '$IMG' | hdrdither 2>/dev/null | head -c 4 | grep -q PNG"
check "16-bit png" bash -c "hdrgamma '$IMG' | hdrdither --bits 16 -o '$T/x16.png' && iinfo '$T/x16.png' | grep -q uint16"
check "10-bit dpx" bash -c "hdrgamma '$IMG' | hdrdither --bits 10 -o '$T/x.dpx' && iinfo -v '$T/x.dpx' | grep -q 'oiio:BitsPerSample: 10'"
check "same command, same bytes" bash -c "hdrgamma '$IMG' | hdrdither -o '$T/a.png' && mv '$T/a.png' '$T/first.png' && hdrgamma '$IMG' | hdrdither -o '$T/a.png' && cmp -s '$T/a.png' '$T/first.png'"
check "threads do not change the bytes" bash -c "hdrgamma --threads 1 '$IMG' | hdrdither --threads 1 --seed 7 > '$T/t1.png' && hdrgamma --threads 2 '$IMG' | hdrdither --threads 2 --seed 7 > '$T/t2.png' && cmp -s '$T/t1.png' '$T/t2.png'"
check "every display encodes" bash -c "for d in sRGB Rec.1886 G2.2-Rec.709 Display-P3 P3-D65 Rec.2100-PQ Rec.2100-HLG; do hdrgamma --display \$d '$IMG' > /dev/null || exit 1; done"
check "-v reports stages on stderr" bash -c "hdrgamma -v '$IMG' 2>&1 >/dev/null | grep -q 'display transform'"

# --- hard inputs ------------------------------------------------------------
# 1x1 PFM, and a 2x1 PFM holding NaN and 1.0 (little-endian floats).
f1='\000\000\200\077' fnan='\000\000\300\177'
printf "PF\n1 1\n-1.0\n$f1$f1$f1" > "$T/one.pfm"
check "1x1 image" bash -c "hdrgamma '$T/one.pfm' | hdrdither -o '$T/one.png' && iinfo '$T/one.png' | grep -q '1 x    1'"
printf "PF\n2 1\n-1.0\n$fnan$f1$f1$f1$f1$f1" > "$T/nan.pfm"
check "NaN fixed with one warning" bash -c "[ \"\$(hdrgamma '$T/nan.pfm' 2>&1 >'$T/nan.exr' | grep -c 'warning: .*1 NaN/Inf pixel replaced by its')\" = 1 ]"
check "fixed pixel is finite" bash -c "oiiotool '$T/nan.exr' --printstats 2>/dev/null | grep -q 'NanCount: 0 0 0'"
expect_error 1 "^hdrgamma: .*nan.pfm: 1 pixel is NaN or Inf \(--nonfinite error\)" "$T/e.exr" -- hdrgamma --nonfinite error "$T/nan.pfm" -o "$T/e.exr"
printf "PF\n2 1\n-1.0\n$fnan$f1$f1$f1$fnan$f1" > "$T/nan2.pfm"
expect_error 1 "^hdrgamma: .*nan2.pfm: 2 pixels are NaN or Inf \(--nonfinite error\)" "$T/e.exr" -- hdrgamma --nonfinite error "$T/nan2.pfm" -o "$T/e.exr"
check "two NaN pixels: one warning, in the plural" bash -c "[ \"\$(hdrgamma '$T/nan2.pfm' 2>&1 >'$T/nan2.exr' | grep -c 'warning: .*2 NaN/Inf pixels replaced by their')\" = 1 ]"

# --- hdrtonemap -------------------------------------------------------------
check "hdrtonemap --help" bash -c "hdrtonemap --help | grep -q 'reinhard02-local'"
expect_error 2 "^hdrtonemap: --op: 'magic' is not linear, maxwhite, .* or ward97 " "" -- hdrtonemap --op magic "$IMG"
expect_error 2 "^hdrtonemap: --accuracy: 'perfect'" "" -- hdrtonemap --accuracy perfect "$IMG"
expect_error 2 "^hdrtonemap: --stats-in needs at least one" "" -- hdrtonemap "$IMG" --stats-in
check "every operator through a pipe" bash -c "for op in linear maxwhite contrast highcontrast nonlinear reinhard02 reinhard02-local drago03 durand02 ward97; do hdrtonemap --op \$op '$IMG' | hdrgamma | hdrdither -o '$T/tm.png' || exit 1; done"
# The DWAB demo image holds zeros and negatives: no operator may give NaN or Inf.
check "no NaN/Inf from any operator on DWAB data" bash -c "for op in linear maxwhite contrast highcontrast nonlinear reinhard02 reinhard02-local drago03 durand02 ward97; do hdrtonemap --nonfinite keep --op \$op '$IMG' -o '$T/op.exr' && oiiotool '$T/op.exr' --printstats | grep -q 'NanCount: 0 0 0' && oiiotool '$T/op.exr' --printstats | grep -q 'InfCount: 0 0 0' || exit 1; done"
check "tone-mapped demo chain" bash -c "hdrtonemap --op reinhard02 '$IMG' | hdrgamma | hdrdither -o '$T/tmdemo.png' && iinfo '$T/tmdemo.png' | grep -q '1024 x  512'"
check "-v prints the statistics used" bash -c "hdrtonemap -v '$IMG' 2>&1 >/dev/null | grep -q 'log-average .* cd/m^2'"
check "hdrtonemap keeps the colour-space tag" bash -c "hdrgamma --to ACEScg '$IMG' | hdrtonemap > '$T/acg.exr' && iinfo -v '$T/acg.exr' | grep -q 'hdrfilm:ColorSpace: \"ACEScg\"'"
# A shot: one stats job per frame, then tone mapping with all of them.
hdrgamma --to lin_rec709 "$IMG" > "$T/f1.exr"
hdrtonemap --op linear --exposure 1 "$IMG" > "$T/f2.exr"
check "stats job writes only the stats" bash -c "hdrtonemap '$T/f1.exr' --stats-out '$T/f1.json' > '$T/none.out' && [ ! -s '$T/none.out' ] && grep -q '\"log_average\"' '$T/f1.json'"
hdrtonemap "$T/f2.exr" --stats-out "$T/f2.json"
check "own stats give the same frame" bash -c "hdrtonemap '$T/f1.exr' -o '$T/own.exr' && hdrtonemap '$T/f1.exr' --stats-in '$T/f1.json' -o '$T/in.exr' && idiff -q -fail 1e-6 '$T/own.exr' '$T/in.exr' >/dev/null"
# maxwhite with the shot's maximum: frame 2 (one stop brighter) stays exactly
# twice frame 1; with their own statistics both would reach white.
check "shot stats are shared by both frames" bash -c "hdrtonemap --op maxwhite '$T/f1.exr' --stats-in '$T/f1.json' '$T/f2.json' -o '$T/s1.exr' && hdrtonemap --op maxwhite '$T/f2.exr' --stats-in '$T/f1.json' '$T/f2.json' -o '$T/s2.exr' && oiiotool '$T/s2.exr' --mulc 0.5 -o '$T/half.exr' && idiff -q -fail 1e-6 '$T/half.exr' '$T/s1.exr' >/dev/null"
check "own stats differ from shot stats" bash -c "hdrtonemap --op maxwhite '$T/f1.exr' -o '$T/own1.exr' && ! idiff -q -fail 1e-3 '$T/own1.exr' '$T/s1.exr' >/dev/null 2>&1"
check "ward97 with shot stats" bash -c "hdrtonemap --op ward97 '$T/f1.exr' --stats-in '$T/f1.json' '$T/f2.json' > /dev/null"
printf '{"count": 3}' > "$T/bad.json"
expect_error 1 "^hdrtonemap: $T/bad.json: incomplete statistics" "$T/o.exr" -- hdrtonemap "$IMG" --stats-in "$T/bad.json" -o "$T/o.exr"
expect_error 1 "^hdrtonemap: $T/nope.json: cannot read" "$T/o.exr" -- hdrtonemap "$IMG" --stats-in "$T/nope.json" -o "$T/o.exr"
check "NaN input tone maps finite" bash -c "hdrtonemap --op durand02 '$T/nan.pfm' 2>/dev/null | oiiotool - --printstats 2>/dev/null | grep -q 'NanCount: 0 0 0' || hdrtonemap --op durand02 '$T/nan.pfm' -o '$T/nan_tm.exr' 2>/dev/null && oiiotool '$T/nan_tm.exr' --printstats | grep -q 'NanCount: 0 0 0'"

# --- hdrbloom ---------------------------------------------------------------
check "hdrbloom --help" bash -c "hdrbloom --help | grep -q 'include-center'"
expect_error 2 "^hdrbloom: --method: 'magic' is not" "" -- hdrbloom --method magic "$IMG"
expect_error 2 "^hdrbloom: --weight: 2 is out of range" "" -- hdrbloom --weight 2 "$IMG"
check "full chain through pipes" bash -c "hdrbloom --radius 0.2 --weight 0.1 '$IMG' | hdrtonemap --op reinhard02 | hdrgamma --display sRGB | hdrdither --bits 8 -o '$T/chain.png' && iinfo '$T/chain.png' | grep -q '1024 x  512'"
check "bloom methods agree" bash -c "hdrbloom --method fft --radius-px 12 '$IMG' -o '$T/b_fft.exr' && hdrbloom --method direct --radius-px 12 '$IMG' -o '$T/b_dir.exr' && idiff -q -fail 1e-4 -failpercent 0 '$T/b_dir.exr' '$T/b_fft.exr' >/dev/null"
check "weight 0 is the identity" bash -c "hdrbloom --weight 0 '$IMG' -o '$T/w0.exr' && idiff -q -a '$IMG' '$T/w0.exr' >/dev/null"
check "1x1 image through hdrbloom" bash -c "hdrbloom '$T/one.pfm' -o '$T/one_b.exr' && idiff -q -a '$T/one.pfm' '$T/one_b.exr' >/dev/null"
check "NaN input blooms finite" bash -c "hdrbloom --radius-px 3 '$T/nan.pfm' -o '$T/nan_b.exr' 2>/dev/null && oiiotool '$T/nan_b.exr' --printstats | grep -q 'NanCount: 0 0 0'"
check "-v names the method" bash -c "hdrbloom -v '$IMG' 2>&1 >/dev/null | grep -q 'method .* (auto)'"
# fast against fft on the demo image: within 1e-3 of its mean luminance (0.54).
check "bloom fast is close to fft" bash -c "hdrbloom --method fast '$IMG' -o '$T/b_fast.exr' && hdrbloom --method fft '$IMG' -o '$T/b_fft2.exr' && idiff -q -fail 5.4e-4 -failpercent 0 '$T/b_fft2.exr' '$T/b_fast.exr' >/dev/null"
check "--radius-px 0 is d = 0: the output is the input" bash -c "hdrbloom -v --radius-px 0 '$IMG' -o '$T/b0.exr' 2> '$T/b0.txt' \
    && grep -q 'd = 0 px' '$T/b0.txt' && idiff -q -a '$IMG' '$T/b0.exr' >/dev/null"
check "a radius far beyond the image, every method but direct" bash -c "for m in fast fft auto; do hdrbloom --method \$m --radius-px 1000000 '$IMG' -o '$T/huge.exr' || exit 1; done"
check "-v reports fast's corrections" bash -c "hdrbloom -v --method fast '$IMG' 2>&1 >/dev/null | grep -q 'factor 2, .* near fields corrected'"

# --- hdrfilter ----------------------------------------------------------------
# A text stream of a constant (awk), and the same samples in binary (perl).
awk 'BEGIN { srand(3); print "HDRSAMPLES 1\nresolution 32 24\nchannels R G B A\nformat text\nend";
             for (i = 0; i < 20000; i++) printf "%.6f %.6f 0.25 0.5 0.75 1\n", rand() * 32, rand() * 24 }' > "$T/s.txt"
perl -e 'open(F, "<", $ARGV[0]); print "HDRSAMPLES 1\nresolution 32 24\nchannels R G B A\nformat binary\nend\n";
         while (<F>) { next unless /^[0-9]/; print pack("f<*", split) }' "$T/s.txt" > "$T/s.bin"
check "hdrfilter --help" bash -c "hdrfilter --help | grep -q 'HDRSAMPLES'"
check "text stream through a pipe" bash -c "cat '$T/s.txt' | hdrfilter --filter mitchell -o '$T/s.exr' && iinfo '$T/s.exr' | grep -q '32 x   24, 4 channel'"
check "a constant stays constant" bash -c "oiiotool '$T/s.exr' --printstats | grep -q 'Stats Avg: 0.250000 0.500000 0.750000 1.000000'"
check "binary stream equals text stream" bash -c "hdrfilter --filter mitchell '$T/s.bin' -o '$T/b.exr' && idiff -q -a '$T/s.exr' '$T/b.exr' >/dev/null"
check "--extent" bash -c "[ \"\$(hdrfilter --extent --filter mitchell '$T/s.txt')\" = '-2 35 -2 27' ]"
check "--crop sets the data window" bash -c "hdrfilter --crop 0.25,0.75,0,0.5 '$T/s.txt' -o '$T/c.exr' && oiiotool --info -v '$T/c.exr' > '$T/c.txt' \
    && grep -q ':   16 x   12, 4 channel' '$T/c.txt' && grep -q 'pixel data origin: x=8, y=0' '$T/c.txt' && grep -qi 'full/display size: 32 x 24' '$T/c.txt'"
check "--write-every ends with the full image" bash -c "hdrfilter --write-every 5000 --filter mitchell '$T/s.txt' -o '$T/w.exr' && idiff -q -a '$T/s.exr' '$T/w.exr' >/dev/null"
# A renderer still rendering: the progressive file appears before the stream ends.
progressive() {
    rm -f "$T/prog.exr" "$T/prog.seen"
    { head -n 5006 "$T/s.txt"; sleep 1; [ -f "$T/prog.exr" ] && touch "$T/prog.seen"; tail -n 1000 "$T/s.txt"; } \
        | hdrfilter --write-every 5000 -o "$T/prog.exr" && [ -f "$T/prog.seen" ]
}
check "--write-every writes while the renderer runs" progressive
check "--to CIE-XYZ-D65 tags the output" bash -c "hdrfilter --to CIE-XYZ-D65 '$T/s.txt' -o '$T/xyz.exr' && iinfo -v '$T/xyz.exr' | grep -q 'hdrfilm:ColorSpace: \"CIE-XYZ-D65\"'"
check "image mode downsamples" bash -c "hdrfilter --filter mitchell --resolution 256x128 '$IMG' | hdrgamma | hdrdither -o '$T/small.png' && iinfo '$T/small.png' | grep -q '256 x  128'"
check "image mode skips NaN pixels kept by --nonfinite keep" bash -c "hdrfilter --nonfinite keep --filter mitchell '$T/nan.pfm' -o '$T/nan_f.exr' 2>/dev/null && oiiotool '$T/nan_f.exr' --printstats | grep -q 'NanCount: 0 0 0'"
# Upsampling widens the filter by the factor: every output pixel is reached
# (the box of width 0.5 left 36 % of a 1.25x upsampling's pixels black), a
# positive filter keeps a ramp within its range, and the box at 2x is each
# input pixel repeated 2x2 (oiiotool's --resize with its box filter).
oiiotool --pattern fill:left=0.1,0.1,0.1:right=2,2,2 64x32 3 -d float -o "$T/ramp.exr"
for f in box triangle gaussian mitchell sinc lanczos; do
    for res in 80x40 128x64 200x100; do
        check "$f, image mode up to $res: every pixel reached" bash -c \
            "hdrfilter -v --filter $f --resolution $res '$T/ramp.exr' -o '$T/up.exr' 2>&1 | grep -q ', 0 pixels with no weight'"
        case $f in box|triangle|gaussian)
            check "$f, image mode up to $res: within the ramp's range" bash -c \
                "oiiotool '$T/up.exr' --printstats | awk '/Stats Min/ {m = \$3} /Stats Max/ {M = \$3} END {exit !(m >= 0.0999 && M <= 2.0001 && M > 1)}'" ;;
        esac
    done
done
hdrfilter --resolution 128x64 "$T/ramp.exr" -o "$T/box2.exr"
oiiotool "$T/ramp.exr" --resize:filter=box 128x64 -o "$T/box2_oiio.exr"
check "image mode box 2x up: each pixel repeated 2x2, as oiiotool's box resize" \
    bash -c "idiff -q -a -fail 0 '$T/box2.exr' '$T/box2_oiio.exr' > /dev/null"
check "image mode box identity" bash -c "hdrfilter --keep-negative '$IMG' -o '$T/ident.exr' && idiff -q -a '$IMG' '$T/ident.exr' >/dev/null"
printf 'HDRSAMPLES 1\nresolution 4 4\nchannels Y\nend\nnan 1 1\n2 2 1\n1e30 2 1\n' > "$T/nan.txt"
check "NaN and outside samples: one warning with the counts" bash -c "[ \"\$(hdrfilter '$T/nan.txt' 2>&1 >'$T/nan.exr' | grep -c '1 samples outside the film and 1 with NaN/Inf skipped')\" = 1 ]"
expect_error 2 "^hdrfilter: --write-every rewrites a file" "" -- hdrfilter --write-every 10 "$T/s.txt"
expect_error 2 "^hdrfilter: --resolution is for image input" "$T/o.exr" -- hdrfilter --resolution 8x8 "$T/s.txt" -o "$T/o.exr"
expect_error 2 "^hdrfilter: --filter: unknown filter 'fancy'" "" -- hdrfilter --filter fancy "$T/s.txt"
expect_error 2 "^hdrfilter: --crop: need" "" -- hdrfilter --crop 0.5,0.2,0,1 "$T/s.txt"
printf 'HDRSAMPLES 1\nresolution 4 4\nchannels R G B\ncolour red\nend\n' > "$T/badkey.txt"
expect_error 1 "^hdrfilter: $T/badkey.txt: line 4: unknown header key 'colour'" "$T/o.exr" -- hdrfilter "$T/badkey.txt" -o "$T/o.exr"
printf 'HDRSAMPLES 1\nresolution 4 4\nchannels R\nformat binary\nend\nabcdefghij' > "$T/trunc.bin"
expect_error 1 "^hdrfilter: -: truncated last record" "$T/o.exr" -- bash -c "hdrfilter -o '$T/o.exr' < '$T/trunc.bin'"
printf 'HDRSAMPLES 1\nresolution 4 4\nchannels R\nend\n1 1 x\n' > "$T/nan2.txt"
expect_error 1 "^hdrfilter: $T/nan2.txt: line 5: 'x' is not a number" "$T/o.exr" -- hdrfilter "$T/nan2.txt" -o "$T/o.exr"
printf 'HDRSAMPLES 1\nresolution 100000 100000\nchannels R\nend\n' > "$T/huge.txt"
expect_error 1 "^hdrfilter: $T/huge.txt: resolution 100000x100000 is more than --max-pixels" "$T/o.exr" -- hdrfilter "$T/huge.txt" -o "$T/o.exr"
expect_error 1 "^hdrfilter: -: empty input" "$T/o.exr" -- bash -c "hdrfilter -o '$T/o.exr' < /dev/null"

# --- bad input: one line, exit 1, no output ---------------------------------
expect_error 1 "^hdrgamma: $T/nope.exr: no such file$" "$T/o.png" -- hdrgamma "$T/nope.exr" -o "$T/o.png"
expect_error 1 "^hdrgamma: -: empty input" "$T/o.png" -- bash -c "hdrgamma -o '$T/o.png' < /dev/null"
expect_error 1 "^hdrdither: -: empty input" "$T/o.png" -- bash -c "true | hdrdither -o '$T/o.png'"
hdrgamma "$IMG" > "$T/full.exr"
head -c 3000000 "$T/full.exr" > "$T/trunc.exr"
expect_error 1 "^hdrgamma: $T/trunc.exr: " "$T/o.exr" -- hdrgamma "$T/trunc.exr" -o "$T/o.exr"
expect_error 1 "^hdrgamma: -: " "$T/o.exr" -- bash -c "hdrgamma -o '$T/o.exr' < '$T/trunc.exr'"
head -c 5000 /dev/urandom | tr -d '\166#P' > "$T/garbage.bin"
expect_error 1 "^hdrgamma: $T/garbage.bin: not an image" "$T/o.exr" -- hdrgamma "$T/garbage.bin" -o "$T/o.exr"
printf 'PF\n100000 100000\n-1.0\n0000' > "$T/huge.pfm"
expect_error 1 "^hdrgamma: $T/huge.pfm: image is 100000x100000 .*--max-pixels" "$T/o.exr" -- hdrgamma "$T/huge.pfm" -o "$T/o.exr"
expect_error 1 "^hdrgamma: -: image is 100000x100000" "" -- bash -c "hdrgamma < '$T/huge.pfm' > /dev/null"
expect_error 2 "^hdrgamma: .*: unknown colour space 'nope'" "$T/o.exr" -- hdrgamma --colorspace nope "$IMG" -o "$T/o.exr"
expect_error 2 "^hdrgamma: .*: unknown colour space 'nope'" "$T/o.exr" -- hdrgamma --to nope "$IMG" -o "$T/o.exr"
expect_error 2 "^hdrgamma: .*: unknown display 'Cinema'" "$T/o.exr" -- hdrgamma --display Cinema "$IMG" -o "$T/o.exr"
# Checked against the config before any input is read, and said without the
# library's function name.
expect_error 2 "^hdrgamma: [^:]*config.ocio: unknown display 'Cinema' \(the config has: sRGB" "" -- hdrgamma --display Cinema "$T/no-such-input.exr"
expect_error 2 "^hdrgamma: [^:]*config.ocio: display 'sRGB' has no view 'Vivid' \(it has: " "" -- hdrgamma --view Vivid "$T/no-such-input.exr"
expect_error 2 "^hdrgamma: [^:]*config.ocio: unknown colour space 'nope'" "" -- hdrgamma --display-linear nope "$T/no-such-input.exr"
expect_error 1 "^hdrgamma: $T/missing.ocio: colour config not found" "$T/o.exr" -- hdrgamma --colorconfig "$T/missing.ocio" "$IMG" -o "$T/o.exr"
expect_error 1 "^hdrgamma: $T/no/such/dir/o.png: cannot write: folder '$T/no/such/dir' does not exist" "" -- hdrgamma "$IMG" -o "$T/no/such/dir/o.png"
expect_error 2 "^hdrgamma: $T/o.xyz: cannot tell the output format" "$T/o.xyz" -- hdrgamma "$IMG" -o "$T/o.xyz"
expect_error 1 "^hdrgamma: $T: is a folder" "" -- hdrgamma "$IMG" -o "$T"

# An existing output is untouched by a failing run, and no temporary is left.
printf 'precious' > "$T/keep.png"
expect_error 1 "no such file" "" -- hdrgamma "$T/nope.exr" -o "$T/keep.png"
expect_error 2 "unknown display" "" -- hdrgamma --display Cinema "$IMG" -o "$T/keep.png"
# An output that is a symbolic link is written through it (the link stays);
# a file replaced keeps its mode; a FIFO is written into, not replaced.
printf old > "$T/target.exr"; chmod 640 "$T/target.exr"; ln -sf target.exr "$T/link.exr"
check "an output link stays a link, its target written with its mode" bash -c "hdrgamma '$IMG' -o '$T/link.exr' \
    && [ -L '$T/link.exr' ] && [ \"\$(stat -c %a '$T/target.exr')\" = 640 ] && iinfo '$T/target.exr' | grep -q openexr"
# The reader holds none of the test's output open, and gives up after 30 s:
# if the tool never opens the FIFO, the test fails instead of hanging.
rm -f "$T/fifo.exr"; mkfifo "$T/fifo.exr"
check "an output FIFO is written into" bash -c "(timeout 30 cat '$T/fifo.exr' > '$T/fifo.out' 2> /dev/null < /dev/null &) ; hdrgamma '$IMG' -o '$T/fifo.exr' \
    && [ -p '$T/fifo.exr' ] && sleep 0.5 && iinfo '$T/fifo.out' | grep -q openexr"
rm -f "$T/fifo.exr" "$T/link.exr" "$T/target.exr" "$T/fifo.out"
# (hdrtonemap's --stats-out, written after the image, is checked before it.)
printf 'precious' > "$T/keep.exr"
expect_error 1 "^hdrtonemap: $T/nodir/s.json: cannot write the statistics: cannot write: folder '$T/nodir' does not exist" "" -- \
    hdrtonemap "$IMG" -o "$T/keep.exr" --stats-out "$T/nodir/s.json"
check "existing output untouched" bash -c "[ \"\$(cat '$T/keep.png')\" = precious ] && [ \"\$(cat '$T/keep.exr')\" = precious ]"
# A PFM cut short, named or on standard input: the same words.
hdrgamma "$IMG" -o "$T/full.pfm"
head -c 1000 "$T/full.pfm" > "$T/cut.pfm"
expect_error 1 "^hdrgamma: $T/cut.pfm: truncated PFM file \(1000 of [0-9]+ bytes\)$" "$T/o.exr" -- hdrgamma "$T/cut.pfm" -o "$T/o.exr"
expect_error 1 "^hdrgamma: -: truncated PFM file \(1000 of [0-9]+ bytes\)$" "" -- bash -c "hdrgamma < '$T/cut.pfm' > /dev/null"
check "a whole PFM by name reads as on standard input" bash -c "hdrtonemap '$T/full.pfm' -o '$T/pfm.exr' && hdrtonemap < '$T/full.pfm' > '$T/ref.exr' \
    && idiff -q -a '$T/pfm.exr' '$T/ref.exr' >/dev/null"
# A multi-part EXR by name: its first part, with a warning saying so.
oiiotool --pattern constant:color=1,0,0 16x8 3 --pattern constant:color=0,1,0 16x8 3 --siappend -o "$T/mp.exr"
check "a multi-part EXR: the first part, and a warning" bash -c "hdrgamma --to lin_rec709 '$T/mp.exr' -o '$T/mp1.exr' 2> '$T/mp.txt' \
    && grep -q '^hdrgamma: warning: $T/mp.exr: 2 parts (subimages): only the first is read$' '$T/mp.txt' \
    && oiiotool '$T/mp1.exr' --printstats | grep -q 'Stats Avg: 1.000000 0.000000 0.000000'"
check "no temporaries left" no_temporaries "$T"

# A closed pipe: a clear error, exit 1, not a crash.
err=$(hdrgamma "$IMG" 2>"$T/epipe.txt" | head -c 100 > /dev/null; echo "${PIPESTATUS[0]}")
check "broken pipe exits 1" [ "$err" = 1 ]
check "broken pipe message" grep -q "^hdrgamma: -: broken pipe" "$T/epipe.txt"

# A terminal: binary output refused, and no waiting on a terminal for input.
# on_tty TEXT COMMAND...: run with stdin and stdout on a pseudo-terminal; passes
# when it exits 1 having printed TEXT (and no image data).
on_tty() {
    python3 - "$@" <<'PY'
import os, pty, sys
want, argv = sys.argv[1].encode(), sys.argv[2:]
pid, fd = pty.fork()
if pid == 0:
    os.execv(argv[0], argv)
out = b""
while True:
    try:
        chunk = os.read(fd, 4096)
    except OSError:
        break
    if not chunk:
        break
    out += chunk
_, status = os.waitpid(pid, 0)
sys.exit(0 if os.WEXITSTATUS(status) == 1 and want in out and len(out) < 300 else 1)
PY
}
# (python3 opens the terminal; scripts/install-deps installs it.)
check "refuses binary to a terminal" on_tty "refusing to write image data to a terminal" "$BIN/hdrgamma" "$IMG"
check "no input from a terminal" on_tty "standard input is a terminal" "$BIN/hdrgamma" -o "$T/tty.exr"

finish cli
