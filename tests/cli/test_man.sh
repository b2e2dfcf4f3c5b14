#!/usr/bin/env bash
# The manual pages and the bash completion, as a user meets them.
#   tests/cli/test_man.sh BUILDDIR SOURCEDIR
set -u
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$2" && pwd)
BIN=$BUILD/bin
MAN=$BUILD/share/man
export PATH="$BIN:$PATH"
unset OCIO
T=$(mktemp -d /tmp/hdrfilm-man-XXXXXX)
trap 'rm -rf "$T"' EXIT
. "$SRC/tests/cli/lib.sh"
TOOLS="hdrfilter hdrbloom hdrtonemap hdrgamma hdrdither"

# groff with every warning on prints nothing for a clean page.
clean_roff() { local w; w=$(groff -man -ww -z "$1" 2>&1) && [ -z "$w" ] || { echo "$w" >&2; return 1; }; }
# The options of a tool's --help, and the ones its page lacks (help2man
# writes an option as \fB\-\-name\fR).
options() { "$1" --help | sed -n 's/^ \{1,\}\(--*[A-Za-z][-A-Za-z0-9]*\).*/\1/p'; }
missing_options() {  # missing_options TOOL PAGE: each option the OPTIONS section lacks
    local o
    sed -n '/^\.SH OPTIONS/,/^\.SH /p' "$2" > "$T/options"
    for o in $(options "$1"); do
        grep -qF -- "\\fB$(printf '%s' "$o" | sed 's/-/\\-/g')\\fR" "$T/options" || echo "$o"
    done
}
sections() { MANWIDTH=100 man -l "$1" 2>/dev/null | grep -E '^[A-Z][A-Z ]+$'; }

for t in $TOOLS; do
    page=$MAN/man1/$t.1
    check "$t.1 exists" test -s "$page"
    check "$t.1 renders without groff warnings" clean_roff "$page"
    m=$(missing_options "$BIN/$t" "$page")
    check "$t.1 has every option of --help (missing: $m)" test -z "$m"
    check "$t --help has options to check" test "$(options "$BIN/$t" | wc -l)" -ge 15
    sections "$page" > "$T/sections"
    for s in NAME SYNOPSIS DESCRIPTION OPTIONS EXAMPLES ENVIRONMENT FILES "EXIT STATUS" "SEE ALSO"; do
        check "$t.1 has the section $s" grep -qx "$s" "$T/sections"
    done
    check "$t.1 names the peers" bash -c "MANWIDTH=300 man -l '$page' 2>/dev/null | grep -q 'oiiotool(1)'"
done
check "hdrtonemap.1 gives reinhard02's paper" \
    bash -c "MANWIDTH=200 man -l '$MAN/man1/hdrtonemap.1' 2>/dev/null | grep -q 'Reinhard et al. 2002'"
check "hdrfilm.7 exists" test -s "$MAN/man7/hdrfilm.7"
check "hdrfilm.7 renders without groff warnings" clean_roff "$MAN/man7/hdrfilm.7"
check "hdrfilm.7 covers the stream, colour, sequences, samples" \
    bash -c "test \"\$(MANWIDTH=100 man -l '$MAN/man7/hdrfilm.7' 2>/dev/null | grep -cE '^(THE STREAM|COLOUR MANAGEMENT|FRAME SEQUENCES|THE SAMPLE STREAM)$')\" -eq 4"

# The checks can fail: a page with one option taken out, and one with a
# malformed request.
sed '/^\\fB\\-\\-op\\fR NAME/,+1d' "$MAN/man1/hdrtonemap.1" > "$T/cut.1"
check "a page without --op is caught" test "$(missing_options "$BIN/hdrtonemap" "$T/cut.1")" = "--op"
printf '.TH X 1\n.SH NAME\nx \\- y\n.BOGUS\n\\fBunclosed\n' > "$T/bad.1"
check "a page with groff warnings is caught" bash -c "$(declare -f clean_roff); ! clean_roff '$T/bad.1' 2>/dev/null"

# Completion, driven as bash drives it: the function `complete -p` names,
# with COMP_WORDS and COMP_CWORD set.
complete_words() {  # complete_words WORD...: the last word is the one completed
    bash -c '
        . "$0"
        fn=$(complete -p "$1" | sed "s/.*-F \([^ ]*\).*/\1/")
        COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1))
        "$fn"
        printf "%s\n" "${COMPREPLY[@]}"' "$SRC/scripts/bash-completion/hdrfilm" "$@"
}
got=$(complete_words hdrtonemap --op rein | tr '\n' ' ')
check "hdrtonemap --op rein<TAB> gives reinhard02 (got: $got)" test "$got" = "reinhard02 reinhard02-local "
got=$(complete_words hdrtonemap --scene | tr '\n' ' ')
check "hdrtonemap --scene<TAB> gives --scene-nits (got: $got)" test "$got" = "--scene-nits "
got=$(complete_words hdrbloom --method f | tr '\n' ' ')
check "hdrbloom --method f<TAB> (got: $got)" test "$got" = "fft fast "
got=$(complete_words hdrdither --method floyd | tr '\n' ' ')
check "hdrdither --method floyd<TAB> (got: $got)" test "$got" = "floyd-steinberg "
got=$(complete_words hdrfilter --filter mi | tr '\n' ' ')
check "hdrfilter --filter mi<TAB> (got: $got)" test "$got" = "mitchell "
got=$(complete_words hdrgamma --display Rec.2100 | tr '\n' ' ')
check "hdrgamma --display Rec.2100<TAB> (got: $got)" test "$got" = "Rec.2100-PQ Rec.2100-HLG "
got=$(complete_words hdrgamma --display Rec.1886 --view "" | tr '\n' ' ')
check "hdrgamma --view<TAB> gives the display's views (got: $got)" test "$got" = "Standard Raw "
got=$(complete_words hdrgamma --colorspace lin_rec | tr '\n' ' ')
check "--colorspace lin_rec<TAB> (got: $got)" test "$got" = "lin_rec709 lin_rec2020 "
# The config in use: one with other names, given on the line.
cat > "$T/other.ocio" <<'OCIO'
ocio_profile_version: 2
roles: {default: scene_a, scene_linear: scene_a}
displays:
  My Display: [!<View> {name: My View, colorspace: scene_b}]
active_displays: []
active_views: []
colorspaces:
  - !<ColorSpace> {name: scene_a, encoding: scene-linear}
  - !<ColorSpace> {name: scene_b, encoding: scene-linear}
OCIO
got=$(complete_words hdrgamma --colorconfig "$T/other.ocio" --display "" | tr '\n' ' ')
check "--display<TAB> from --colorconfig, a name with spaces one word (got: $got)" test "$got" = 'My\ Display '
got=$(OCIO=$T/other.ocio complete_words hdrbloom --colorspace scene | tr '\n' ' ')
check "--colorspace<TAB> from \$OCIO (got: $got)" test "$got" = "scene_a scene_b "
got=$(complete_words hdrgamma --colorconfig ocio://default --display sRGB | tr '\n' ' ')
check "--display<TAB> on the ACES CG config (got: $got)" test "$got" = 'sRGB\ -\ Display '
got=$(complete_words hdrgamma --colorconfig ocio://default --display "sRGB - Display" --view ACES | tr '\n' ' ')
check "--view<TAB> of an ACES display (got: $got)" test "$got" = 'ACES\ 1.0\ -\ SDR\ Video '
check "hdrgamma.1 names the shipped ACES configs" grep -q 'studio\\-config\\-v1.0.0' "$MAN/man1/hdrgamma.1"
check "--list of an unknown option is a usage error" bash -c "hdrbloom --list nope 2>/dev/null; test \$? -eq 2"

finish man
