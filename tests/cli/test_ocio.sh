#!/usr/bin/env bash
# The tools with studio OCIO configs (docs/color.md): the ACES CG and studio
# configs shipped in ocio/aces/ and hdrfilm's ocio/config.ocio, as a user
# runs them, against oiiotool's --ociodisplay on the same config.
#   tests/cli/test_ocio.sh BINDIR SOURCEDIR
set -u
BIN=$1
SRC=$2
T=$(mktemp -d /tmp/hdrfilm-ocio-XXXXXX)
trap 'rm -rf "$T"' EXIT
export PATH="$BIN:$PATH"
unset OCIO

source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

CG=$SRC/ocio/aces/cg-config-v1.0.0_aces-v1.3_ocio-v2.1.ocio
STUDIO=$SRC/ocio/aces/studio-config-v1.0.0_aces-v1.3_ocio-v2.1.ocio
OURS=$SRC/ocio/config.ocio
# A real HDR image (pbrt's courtyard, values to 26 and below 0), small so
# that every pair runs quickly; float, uncompressed (oiiotool keeps the
# input's compression, and DWA is lossy).
IMG=$T/courtyard.exr
oiiotool "$SRC/data/courtyard.exr" --resize 128x64 -d float --compression none -o "$IMG"
DIM=$T/courtyard-dim.exr
# 1/100 of it, without its negatives: under 100 nits everywhere.  (With
# negatives, pbrt's rule sets them to 0, and HLG's OOTF, a gain from the
# luminance of all three channels, then changes the others too: by up to
# 5e-3 in code on this image.)
oiiotool "$IMG" --mulc 0.01 --clamp:min=0 -d float --compression none -o "$DIM"

# "display|view" for every pair of a config, as OCIO lists them.
pairs() {
    ociocheck --iconfig "$1" 2>/dev/null | sed -n '/(Display, View) pairs/,/Roles/p' \
        | grep '^(' | sed 's/^(\(.*\), \([^,]*\))$/\1|\2/'
}
# pair_check CFG SRC DISPLAY VIEW IN TOL: one oiiotool run on the outputs
# of hdrgamma --gamut none ($T/none.exr, of $IMG) and of the default
# ($T/scale.exr, of IN), against oiiotool's --ociodisplay on the same
# config, display and view.  Prints "NONE INRANGE MASKED": max |none -
# oiiotool|; whether the default is finite and in [0,1]^3; max |default -
# oiiotool| over pixels where oiiotool's lies in [0,1]^3 (pbrt's rule
# changes only the others).  (oiiotool prints --rangecheck on stderr.)
pair_check() {
    local cfg=$1 src=$2 d=$3 v=$4 in=$5
    oiiotool --colorconfig "$cfg" "$T/none.exr" "$IMG" --ociodisplay:from=$src "$d" "$v" --absdiff --printstats \
        "$T/scale.exr" --printstats --rangecheck 0,0,0 1,1,1 \
        "$in" --ociodisplay:from=$src "$d" "$v" --dup --clamp:min=0:max=1 --absdiff --maxchan --mulc 1e9 \
        --clamp:min=0:max=1 --invert:chbegin=0:chend=1 \
        "$T/scale.exr" "$in" --ociodisplay:from=$src "$d" "$v" --absdiff --maxchan --mul --printstats 2>&1 \
    | awk '/Stats Max:/ { n++; m = $3; for (i = 4; i <= NF - 1; ++i) if ($i + 0 > m + 0) m = $i; max[n] = m }
           /NanCount:/ { nan += $3 + $4 + $5 } /InfCount:/ { inf += $3 + $4 + $5 }
           /< 0,0,0/ { lo = $1 } /> 1,1,1/ { hi = $1 }
           END { print max[1], (nan == 0 && inf == 0 && lo == 0 && hi == 0 ? "yes" : "no"), max[3] }'
}
le() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 <= b + 0) }'; }

# --- every display/view pair against oiiotool -----------------------------
npairs=0
for cfg in "$CG" "$STUDIO" "$OURS"; do
    src=ACEScg
    [ "$cfg" = "$OURS" ] && src=lin_rec709
    name=$(basename "$cfg")
    while IFS='|' read -r d v; do
        npairs=$((npairs + 1))
        in=$IMG
        case "$d|$v" in
        # HDR displays under a view that does not tone-map: pbrt's rule caps
        # display-relative 1.0 (100 nits, --peak-nits), below the code's 1;
        # the default is compared on $DIM, all under 100 nits.
        *PQ*'|Un-tone-mapped' | *HLG*'|Un-tone-mapped' | *ST2084*'|Un-tone-mapped' | Rec.2100-*'|Standard')
            in=$DIM ;;
        esac
        tol=1e-4
        case "$d" in *HLG*) tol=5e-4 ;; esac  # the HLG curve's float round trip
        rm -f "$T/none.exr" "$T/scale.exr"
        check "$name '$d' '$v': hdrgamma runs" bash -c \
            "hdrgamma --colorconfig '$cfg' --colorspace $src --display '$d' --view '$v' --gamut none '$IMG' -o '$T/none.exr' \
             && hdrgamma --colorconfig '$cfg' --colorspace $src --display '$d' --view '$v' '$in' -o '$T/scale.exr' 2>/dev/null"
        read -r none inrange masked < <(pair_check "$cfg" $src "$d" "$v" "$in")
        echo "$name|$d|$v|none $none|default in [0,1] $inrange|default vs oiiotool inside $masked" >> "$T/pairs.txt"
        check "$name '$d' '$v': --gamut none equals oiiotool within 1e-4 ($none)" le "$none" 1e-4
        [ "$v" = Raw ] && continue  # data: the pixels pass, as in OCIO (none = oiiotool)
        check "$name '$d' '$v': default finite and in [0,1]" test "$inrange" = yes
        check "$name '$d' '$v': default equals oiiotool within $tol where that is in [0,1] ($masked)" le "$masked" $tol
    done < <(pairs "$cfg")
done
check "all pairs seen (15 CG + 39 studio + 14 hdrfilm)" test "$npairs" -eq 68
[ -n "${HDRFILM_OCIO_REPORT:-}" ] && cp "$T/pairs.txt" "$HDRFILM_OCIO_REPORT"

# --- out-of-gamut hue -------------------------------------------------------
# Rec.709 (4, 2, 1) on sRGB, un-tone-mapped: pbrt's rule divides by 4 ->
# (1, 0.5, 0.25), whose sRGB codes are 1, 0.735357, 0.537099 (IEC 61966-2-1).
oiiotool --pattern constant:color=4,2,1 4x4 3 -d float -o "$T/orange.exr"
hdrgamma --colorconfig "$CG" --colorspace lin_rec709 --display "sRGB - Display" --view Un-tone-mapped \
    "$T/orange.exr" -o "$T/orange-srgb.exr"
oiiotool --pattern constant:color=1,0.735357,0.537099 4x4 3 -d float -o "$T/orange-want.exr"
check "out-of-gamut (4,2,1) keeps its hue: (1, 0.5, 0.25) encoded" \
    idiff -q -fail 2e-4 -failpercent 0 "$T/orange-srgb.exr" "$T/orange-want.exr"
# ACEScg (0, 1, 0) is outside Rec.709: a negative red there.  The default
# sets it to 0 and keeps green and blue as OCIO gives them.
oiiotool --pattern constant:color=0,1,0 4x4 3 -d float -o "$T/green.exr"
oiiotool --colorconfig "$CG" "$T/green.exr" --ociodisplay:from=ACEScg "sRGB - Display" "ACES 1.0 - SDR Video" \
    -d float --compression none -o "$T/green-oiio.exr" 2>/dev/null
hdrgamma --colorconfig "$CG" --colorspace ACEScg --display "sRGB - Display" --view "ACES 1.0 - SDR Video" \
    "$T/green.exr" -o "$T/green-h.exr"
check "ACES SDR view: OCIO gives a negative red for ACEScg green" \
    bash -c "oiiotool '$T/green-oiio.exr' --printstats 2>/dev/null | grep 'Stats Min' | awk '{ n++; neg = \$3 < -0.01 } END { exit !(n == 1 && neg) }'"
check "ACES SDR view default: that red is 0, green and blue OCIO's" bash -c \
    "oiiotool '$T/green-oiio.exr' --clamp:min=0:max=1 -d float -o '$T/green-clamped.exr' 2>/dev/null \
     && idiff -q -fail 2e-4 -failpercent 0 '$T/green-h.exr' '$T/green-clamped.exr' >/dev/null"

# --- the encoding's curve table (curve_table.h) and --ocio-exact ------------
# The configs' default displays (sRGB) encode as a matrix and curves: by
# default through the table, which differs from OCIO's processor
# (--ocio-exact) by at most 2e-6 in code, and does differ (else the table
# would not be in use).
for cfg in "$OURS" "$CG"; do
    src=lin_rec709
    [ "$cfg" = "$CG" ] && src=ACEScg
    hdrgamma --colorconfig "$cfg" --colorspace $src "$IMG" -o "$T/tab.exr"
    hdrgamma --colorconfig "$cfg" --colorspace $src --ocio-exact "$IMG" -o "$T/exact.exr"
    check "$(basename "$cfg") sRGB: the curve table within 2e-6 of --ocio-exact" \
        idiff -q -fail 2e-6 -failpercent 0 "$T/tab.exr" "$T/exact.exr"
    check "$(basename "$cfg") sRGB: the curve table in use (not --ocio-exact's bytes)" \
        bash -c "! cmp -s '$T/tab.exr' '$T/exact.exr'"
done
# A view that is not a matrix and curves under --gamut none (the ACES
# output transform) is OCIO's processor either way: the same bytes.
hdrgamma --colorconfig "$CG" --colorspace ACEScg --gamut none "$IMG" -o "$T/aces-tab.exr"
hdrgamma --colorconfig "$CG" --colorspace ACEScg --gamut none --ocio-exact "$IMG" -o "$T/aces-exact.exr"
check "ACES view, --gamut none: OCIO's processor with or without --ocio-exact (cmp)" \
    cmp -s "$T/aces-tab.exr" "$T/aces-exact.exr"

# --- the issue's command, and defaults --------------------------------------
cp "$CG" "$T/cg-config.ocio"
check "hdrgamma --colorconfig cg-config.ocio --display 'sRGB - Display' --view 'ACES 1.0 - SDR Video' -> png, silent" \
    bash -c "cd '$T' && err=\$(hdrgamma --colorconfig cg-config.ocio --display 'sRGB - Display' \
               --view 'ACES 1.0 - SDR Video' courtyard.exr -o out.png 2>&1) && [ -z \"\$err\" ] \
             && iinfo out.png | grep -q '128 x   64'"
check "defaults: the config's display and view (sRGB - Display, ACES 1.0 - SDR Video)" bash -c \
    "hdrgamma --colorconfig '$CG' '$IMG' -o '$T/d1.exr' && hdrgamma --colorconfig '$CG' \
     --display 'sRGB - Display' --view 'ACES 1.0 - SDR Video' '$IMG' -o '$T/d2.exr' && idiff -q -a '$T/d1.exr' '$T/d2.exr'"
check "untagged input is the config's scene_linear (ACEScg)" bash -c \
    "hdrgamma --colorconfig '$CG' '$IMG' -o '$T/d3.exr' && hdrgamma --colorconfig '$CG' --colorspace ACEScg \
     '$IMG' -o '$T/d4.exr' && idiff -q -a '$T/d3.exr' '$T/d4.exr' \
     && hdrtonemap --colorconfig '$CG' '$IMG' -o '$T/tm.exr' && iinfo -v '$T/tm.exr' | grep -q 'hdrfilm:ColorSpace: \"ACEScg\"'"
check "an untagged input read as lin_rec709 is not (the check above can fail)" bash -c \
    "hdrgamma --colorconfig '$CG' --colorspace lin_rec709 '$IMG' -o '$T/d5.exr' && ! idiff -q -a '$T/d3.exr' '$T/d5.exr' >/dev/null"
check "a role names a colour space (--colorspace scene_linear, --to compositing_log)" bash -c \
    "hdrgamma --colorconfig '$CG' --colorspace scene_linear --to compositing_log '$IMG' -o '$T/r1.exr' \
     && hdrgamma --colorconfig '$CG' --colorspace ACEScg --to ACEScct '$IMG' -o '$T/r2.exr' && idiff -q -a '$T/r1.exr' '$T/r2.exr' \
     && iinfo -v '$T/r1.exr' | grep -q 'hdrfilm:ColorSpace: \"ACEScct\"'"
check "an alias names a colour space (--to lin_ap1 is ACEScg)" bash -c \
    "hdrgamma --colorconfig '$CG' --to lin_ap1 '$IMG' -o '$T/a1.exr' && iinfo -v '$T/a1.exr' | grep -q 'hdrfilm:ColorSpace: \"ACEScg\"'"

# --- OIIO's power-law tag (a PNG's gAMA, hdrgamma --gamma) ------------------
# "Gamma2.2" names no space of the config: the tools add it, in = out^2.2 of
# lin_rec709.  A PNG of 128/255 with gAMA 1/2.2 (oiiotool's) reads as
# (128/255)^2.2 = 0.219520; hdrgamma --gamma's own PNG and EXR read back.
oiiotool --pattern constant:color=0.5,0.5,0.5 4x4 3 --attrib oiio:ColorSpace Gamma2.2 -d uint8 -o "$T/g22.png"
check "a gAMA 1/2.2 PNG decodes as value^2.2 (0.219520)" bash -c \
    "hdrgamma --to lin_rec709 '$T/g22.png' -o '$T/g22lin.exr' \
     && oiiotool '$T/g22lin.exr' --printstats | grep -q 'Stats Avg: 0.21952[0-9] 0.21952[0-9] 0.21952[0-9]'"
for c in "" "--colorconfig $CG"; do
    check "hdrgamma --gamma 2.2's PNG reads back in hdrgamma and hdrtonemap ${c:+(ACES cg config)}" bash -c \
        "hdrgamma $c --gamma 2.2 '$IMG' -o '$T/gm.png' && hdrgamma $c '$T/gm.png' -o '$T/gm2.png' \
         && hdrtonemap $c '$T/gm.png' -o '$T/gm3.exr'"
done
check "hdrgamma --gamma 1.8 --gamut none, then --to lin_rec709: the input again, to float's precision" bash -c \
    "hdrgamma --colorspace lin_rec709 --gamma 1.8 --gamut none '$IMG' -o '$T/g18.exr' \
     && iinfo -v '$T/g18.exr' | grep -q 'hdrfilm:ColorSpace: \"Gamma1.8\"' \
     && hdrgamma --to lin_rec709 '$T/g18.exr' -o '$T/g18lin.exr' \
     && hdrgamma --colorspace lin_rec709 --to lin_rec709 '$IMG' -o '$T/g18ref.exr' \
     && idiff -q -a -fail 1e-6 -failrelative 2e-6 '$T/g18lin.exr' '$T/g18ref.exr' > /dev/null"
expect_error 1 "unknown colour space 'Gamma0.01'" "" -- bash -c \
    "oiiotool '$T/g22.png' --attrib oiio:ColorSpace Gamma0.01 -o '$T/g001.png' && hdrgamma '$T/g001.png' -o '$T/g001.exr'"

# --- hdrtonemap: luminance from the config's XYZ ----------------------------
# The same scene as ACEScg and as lin_rec709 (Linear Rec.709 (sRGB) in the
# CG config) tone-maps to the same picture.
hdrgamma --colorconfig "$CG" --colorspace lin_rec709 --to ACEScg "$IMG" -o "$T/scene-ap1.exr"
for op in reinhard02 maxwhite drago03; do
    check "hdrtonemap --op $op: ACEScg image = the same scene as lin_rec709" bash -c \
        "hdrtonemap --colorconfig '$CG' --op $op --colorspace lin_rec709 '$IMG' -o '$T/tm709.exr' \
         && hdrtonemap --colorconfig '$CG' --op $op '$T/scene-ap1.exr' | hdrgamma --colorconfig '$CG' --to lin_rec709 -o '$T/tmap1.exr' \
         && idiff -q -fail 1e-4 -failpercent 0 '$T/tm709.exr' '$T/tmap1.exr' > /dev/null"
done

# --- ocio:// names and $OCIO ------------------------------------------------
check "ocio://default is the CG config" bash -c \
    "hdrgamma --colorconfig ocio://default --colorconfig-info | grep -q '^name: cg-config-v1.0.0_aces-v1.3_ocio-v2.1$'"
check "ocio://cg-config-... is the shipped copy" bash -c \
    "hdrtonemap --colorconfig ocio://cg-config-v1.0.0_aces-v1.3_ocio-v2.1 --colorconfig-info | grep -q '^config: .*share/hdrfilm/ocio/aces/cg-config-v1.0.0_aces-v1.3_ocio-v2.1.ocio$'"
check "\$OCIO=ocio://studio-config-... is the studio config" bash -c \
    "OCIO=ocio://studio-config-v1.0.0_aces-v1.3_ocio-v2.1 hdrbloom --colorconfig-info | grep -q '^name: studio-config-v1.0.0_aces-v1.3_ocio-v2.1$'"
check "\$OCIO=ocio://default through a pipeline" bash -c \
    "OCIO=ocio://default hdrtonemap '$IMG' | OCIO=ocio://default hdrgamma -o '$T/o1.exr' \
     && hdrtonemap --colorconfig '$CG' '$IMG' | hdrgamma --colorconfig '$CG' -o '$T/o2.exr' && idiff -q -a '$T/o1.exr' '$T/o2.exr'"
known='known: ocio://default, ocio://cg-config-v1.0.0_aces-v1.3_ocio-v2.1, ocio://studio-config-v1.0.0_aces-v1.3_ocio-v2.1'
expect_error 1 "^hdrgamma: ocio://cg-config-latest: unknown built-in colour config \($known\)$" "$T/u.exr" -- \
    hdrgamma --colorconfig ocio://cg-config-latest "$IMG" -o "$T/u.exr"
expect_error 1 "^hdrtonemap: ocio://nope: unknown built-in colour config \($known\)$" "$T/u.exr" -- \
    env OCIO=ocio://nope hdrtonemap "$IMG" -o "$T/u.exr"

# --- quiet OCIO ---------------------------------------------------------------
for tool in hdrgamma hdrtonemap hdrbloom hdrfilter; do
    check "$tool: no OCIO log lines on stderr without -v (CG config)" bash -c \
        "err=\$($tool --colorconfig '$CG' '$IMG' 2>&1 >/dev/null) && [ -z \"\$err\" ]"
done
check "hdrgamma -v: OCIO's lines, each once" bash -c \
    "hdrgamma -v --colorconfig '$CG' '$IMG' '$IMG' -o '$T/v.#.exr' 2> '$T/v.txt' >/dev/null \
     && [ \$(grep -c '^hdrgamma: OCIO: Inactive' '$T/v.txt') -ge 1 ] \
     && [ \$(grep '^hdrgamma: OCIO:' '$T/v.txt' | sort | uniq -d | wc -l) -eq 0 ]"
check "the config is loaded once in a run of several frames" bash -c \
    "[ \$(grep -c '^hdrgamma: colour config .* loaded in' '$T/v.txt') -eq 1 ]"
if command -v strace >/dev/null && strace -f -o /dev/null true 2>/dev/null; then
    check "the config is read once (strace)" bash -c \
        "[ \$(strace -f -e trace=openat hdrgamma --colorconfig '$STUDIO' '$IMG' '$IMG' -o '$T/s.#.exr' 2>&1 \
           | grep -c 'studio-config-v1.0.0_aces-v1.3_ocio-v2.1.ocio\".*= [0-9]') -eq 1 ]"
else
    echo "SKIP: the config is read once (strace): no strace here, or it cannot trace" >&2
fi
check "hdrdither does not load a config" bash -c \
    "hdrgamma --colorconfig '$CG' '$IMG' | hdrdither -v --colorconfig '$T/none.ocio' 2> '$T/dv.txt' >/dev/null \
     && grep -q '^hdrdither: dither ' '$T/dv.txt' && ! grep -q 'colour config' '$T/dv.txt'"

# --- --colorconfig-info -------------------------------------------------------
for tool in hdrgamma hdrdither hdrtonemap hdrbloom hdrfilter; do
    check "$tool --colorconfig-info lists sRGB - Display and ACES 1.0 - SDR Video (CG)" bash -c \
        "$tool --colorconfig '$CG' --colorconfig-info > '$T/info.txt' && grep -q '^config: $CG$' '$T/info.txt' \
         && grep -q '^profile: 2.1$' '$T/info.txt' && grep -q '^  sRGB - Display$' '$T/info.txt' \
         && grep -q '^    ACES 1.0 - SDR Video  (view transform ACES 1.0 - SDR Video' '$T/info.txt' \
         && grep -q '^  ACEScg  (aliases: ACES - ACEScg, lin_ap1)  \[roles: scene_linear\]' '$T/info.txt'"
done
check "--colorconfig-info of hdrfilm's config" bash -c \
    "hdrgamma --colorconfig-info | grep -q '^  lin_rec709  (aliases: linear, lin_srgb, scene_linear_rec709)  \[roles: .*scene_linear'"
expect_error 1 "^hdrgamma: $T/missing.ocio: colour config not found" "" -- hdrgamma --colorconfig "$T/missing.ocio" --colorconfig-info

# --- a config without XYZ -----------------------------------------------------
cat > "$T/noxyz.ocio" <<'EOF'
ocio_profile_version: 2.1
roles:
  default: lin
  scene_linear: lin
displays:
  sRGB:
    - !<View> {name: Raw, colorspace: lin}
colorspaces:
  - !<ColorSpace>
    name: lin
    encoding: scene-linear
EOF
expect_error 1 "^hdrtonemap: .*: the colour config .*noxyz.ocio has no CIE XYZ D65 space \(no role cie_xyz_d65_interchange, no colour space CIE-XYZ-D65, no role XYZ\)$" "$T/nx.exr" -- \
    hdrtonemap --colorconfig "$T/noxyz.ocio" "$IMG" -o "$T/nx.exr"
expect_error 1 "^hdrgamma: .*: --gamma needs a colour space lin_rec709 \(linear Rec.709\), which .*noxyz.ocio lacks$" "$T/ng.exr" -- \
    hdrgamma --colorconfig "$T/noxyz.ocio" --gamma 2.2 "$IMG" -o "$T/ng.exr"
check "--gamma on the CG config: its lin_rec709 alias" hdrgamma --colorconfig "$CG" --gamma 2.2 "$IMG" -o "$T/g22.exr"

finish test_ocio
