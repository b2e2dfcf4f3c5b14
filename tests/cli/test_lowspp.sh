#!/usr/bin/env bash
# hdrfilter at low sample counts, as a user runs it: negative-lobed filters
# (mitchell, sinc, lanczos) on a smooth gradient, L = 0.1 + 0.9 x / 256 over
# a 256 x 256 film, random sample positions over the sample extent that
# `hdrfilter --extent` prints, in a binary sample stream.  Each pixel's
# relative error against the gradient at its centre (an independent
# formula: a symmetric filter's mean of a linear function is its value at
# the centre).  --normalize stable (the default) keeps the worst pixel
# within 0.5 at 1 spp and 0.25 at 2 spp; --normalize pbrt does not.
#   tests/cli/test_lowspp.sh BINDIR SOURCEDIR
set -u
BIN=$1
T=$(mktemp -d /tmp/hdrfilm-cli-lowspp-XXXXXX)
trap 'rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

header() {  # header [SAMPLES]
    printf 'HDRSAMPLES 1\nresolution 256 256\nchannels R G B\nformat binary\n'
    [ -n "${1:-}" ] && printf 'samples %s\n' "$1"
    printf 'end\n'
}
# stream FILTER SPP SEED SUN: records over the filter's sample extent; SUN=1
# puts a disc of radius 2 and L = 10^4 at (128, 128).
stream() {
    local ext; ext=$(header | hdrfilter --extent --filter "$1") || return 1
    perl -e '
        my ($x0, $x1, $y0, $y1, $spp, $seed, $sun) = @ARGV;
        srand($seed);
        my $n = int($spp * ($x1 - $x0) * ($y1 - $y0) + 0.5);
        print "HDRSAMPLES 1\nresolution 256 256\nchannels R G B\nformat binary\nsamples $n\nend\n";
        for (1 .. $n) {
            my $x = $x0 + rand() * ($x1 - $x0), $y = $y0 + rand() * ($y1 - $y0);
            my $L = 0.1 + 0.9 * $x / 256;
            $L = 1e4 if $sun && ($x - 128) ** 2 + ($y - 128) ** 2 <= 4;
            print pack("f<5", $x, $y, $L, $L, $L);
        }' -- $ext "$2" "$3" "$4"
}
# maxerr PFM RADIUS SUN: the largest relative error of R against the
# gradient (with SUN, over the pixels whose footprint, the square within
# RADIUS of the centre, misses the disc: the issue's "farther than the
# filter radius from the sun").
maxerr() {
    perl -e '
        my ($file, $r, $sun) = @ARGV;
        open(my $f, "<:raw", $file) or die;
        local $/; my $d = <$f>;
        $d =~ s/^PF\s+(\d+)\s+(\d+)\s+(\S+)\s//s or die "not a PFM";
        my ($w, $h) = ($1, $2);
        my @v = unpack("f<*", $d);
        my $worst = 0;
        for my $row (0 .. $h - 1) {   # PFM rows run bottom to top
            my $j = $h - 1 - $row;
            for my $i (0 .. $w - 1) {
                my ($cx, $cy) = ($i + 0.5, $j + 0.5);
                if ($sun) {
                    my $cheb = abs($cx - 128) > abs($cy - 128) ? abs($cx - 128) : abs($cy - 128);
                    next unless $cheb - $r > 2;
                }
                my $want = 0.1 + 0.9 * $cx / 256;
                my $e = abs($v[3 * ($row * $w + $i)] - $want) / $want;
                $worst = $e if $e > $worst;
            }
        }
        printf "%.4f\n", $worst;' "$1" "$2" "$3"
}
le() { perl -e 'exit !($ARGV[0] <= $ARGV[1])' "$1" "$2"; }
gt() { perl -e 'exit !($ARGV[0] > $ARGV[1])' "$1" "$2"; }

for f in mitchell sinc lanczos; do
    r=2; [ "$f" = mitchell ] || r=4
    for spp in 1 2; do
        bound=0.5; [ "$spp" = 2 ] && bound=0.25
        for sun in 0 1; do
            stream "$f" "$spp" $((spp * 7 + sun)) "$sun" > "$T/s.bin"
            hdrfilter --filter "$f" --format pfm < "$T/s.bin" > "$T/stable.pfm"
            hdrfilter --filter "$f" --normalize pbrt --format pfm < "$T/s.bin" > "$T/pbrt.pfm"
            es=$(maxerr "$T/stable.pfm" "$r" "$sun"); ep=$(maxerr "$T/pbrt.pfm" "$r" "$sun")
            echo "$f, $spp spp, sun $sun: max relative error stable $es, pbrt $ep"
            check "$f $spp spp sun=$sun: stable's worst pixel $es <= $bound" le "$es" "$bound"
            check "$f $spp spp sun=$sun: pbrt's worst pixel $ep is beyond it (the case is hard)" gt "$ep" "$bound"
        done
    done
done

# -v counts the pixels treated; --normalize pbrt says so; a box filter has
# no negative lobes to treat.
stream mitchell 1 3 0 > "$T/m1.bin"
check "-v counts the pixels blended" bash -c "hdrfilter -v --filter mitchell < '$T/m1.bin' 2>&1 >/dev/null \
    | grep -qE 'normalize stable: [1-9][0-9]* ill-conditioned pixels blended towards their neighbourhood \(kappa 0.3\)'"
check "-v under --normalize pbrt" bash -c "hdrfilter -v --filter mitchell --normalize pbrt < '$T/m1.bin' 2>&1 >/dev/null \
    | grep -q ', normalize pbrt$'"
check "-v with a positive filter" bash -c "hdrfilter -v --filter gaussian < '$T/m1.bin' 2>&1 >/dev/null \
    | grep -q 'normalize stable: no negative lobes'"
check "box: stable and pbrt are the same image" bash -c "hdrfilter --filter box --format pfm < '$T/m1.bin' > '$T/a.pfm' \
    && hdrfilter --filter box --normalize pbrt --format pfm < '$T/m1.bin' > '$T/b.pfm' && cmp -s '$T/a.pfm' '$T/b.pfm'"

# Well-conditioned (jittered 2 x 2 per pixel, and image-mode resampling):
# stable is pbrt's image byte for byte.
perl -e 'srand(5); print "HDRSAMPLES 1\nresolution 64 48\nchannels R G B\nformat binary\nend\n";
    for my $y (-5 .. 52) { for my $x (-5 .. 68) { for my $b (0, 1) { for my $a (0, 1) {
        my ($sx, $sy) = ($x + ($a + rand()) / 2, $y + ($b + rand()) / 2);
        print pack("f<5", $sx, $sy, 0.1 + rand(), 0.5, $sx / 64) } } } }' > "$T/jit.bin"
for f in mitchell sinc lanczos; do
    check "$f, jittered 4 spp: stable = pbrt, byte for byte" bash -c "hdrfilter --filter $f --format pfm < '$T/jit.bin' > '$T/a.pfm' \
        && hdrfilter --filter $f --normalize pbrt --format pfm < '$T/jit.bin' > '$T/b.pfm' && cmp -s '$T/a.pfm' '$T/b.pfm'"
    for res in 32x24 96x72 128x96; do
        check "$f, image mode to $res: stable = pbrt, byte for byte" bash -c "hdrfilter --filter $f --format pfm < '$T/a.pfm' --resolution $res > '$T/ia.pfm' \
            && hdrfilter --filter $f --normalize pbrt --format pfm --resolution $res < '$T/a.pfm' > '$T/ib.pfm' && cmp -s '$T/ia.pfm' '$T/ib.pfm'"
    done
done

# --write-every: the first image, after 0.9 samples per pixel of the
# gradient, has every pixel within [0.5 x 0.1, 1.5 x 1.0].
stream mitchell 2 11 0 > "$T/w.bin"
first() {  # first NORMALIZE: the image written after the first 59000 records
    rm -f "$T/w.pfm" "$T/first.pfm"
    local hbytes; hbytes=$(head -c 200 "$T/w.bin" | perl -e 'local $/; $_ = <STDIN>; print index($_, "end\n") + 4')
    { head -c $((hbytes + 59000 * 20)) "$T/w.bin"
      for _ in $(seq 100); do [ -s "$T/w.pfm" ] && break; sleep 0.1; done
      cp "$T/w.pfm" "$T/first.pfm"
      tail -c +$((hbytes + 59000 * 20 + 1)) "$T/w.bin"; } \
        | hdrfilter --filter mitchell --normalize "$1" --write-every 50000 -o "$T/w.pfm" && [ -s "$T/first.pfm" ]
}
inrange() {
    perl -e 'open(my $f, "<:raw", $ARGV[0]) or die; local $/; my $d = <$f>;
        $d =~ s/^PF\s+\d+\s+\d+\s+\S+\s//s or die; my @v = unpack("f<*", $d);
        my ($lo, $hi) = (1e30, -1e30);
        for (@v) { $lo = $_ if $_ < $lo; $hi = $_ if $_ > $hi }
        print "$lo $hi\n"; exit !($lo >= 0.05 && $hi <= 1.5)' "$1"
}
export -f inrange
check "--write-every: the first image is written" first stable
check "--write-every: its pixels within [0.05, 1.5] ($(inrange "$T/first.pfm"))" inrange "$T/first.pfm"
check "--write-every: pbrt's first image is written too" first pbrt
# (inrange exits 1 for a range outside the bounds, otherwise for a file it cannot read.)
check "--write-every: pbrt's first image is not ($(inrange "$T/first.pfm"))" bash -c "inrange '$T/first.pfm' >/dev/null; [ \$? -eq 1 ]"

expect_error 2 "^hdrfilter: --normalize: 'exact' is not stable or pbrt" "$T/o.exr" -- \
    hdrfilter --normalize exact "$T/m1.bin" -o "$T/o.exr"
check "--list --normalize" bash -c "[ \"\$(hdrfilter --list --normalize | tr '\n' ' ')\" = 'stable pbrt ' ]"

finish cli_lowspp
