#!/usr/bin/env bash
#SBATCH --job-name=hdrfilm-map
#SBATCH --cpus-per-task=1
#SBATCH --output=hdrfilm-map-%A_%a.log
# Pass 3 of a shot on a Slurm cluster (docs/farm.md), an array job: task k
# maps chunk k with the shot's statistics, one stream pipeline over the chunk,
#   hdrtonemap TONEMAP --stats-in WORK/shot.json INPUT --frames <the chunk's> \
#     | hdrgamma GAMMA | hdrdither DITHER -o OUTPUT
# for the frames whose picture is missing.  submit-shot submits it as
#   sbatch --dependency=afterok:<pass 2> --array=0-<chunks - 1> map.sbatch \
#     INPUT FIRST LAST CHUNK OUTPUT WORK TONEMAP GAMMA DITHER THREADS
# INPUT and OUTPUT are printf patterns (f.%04d.exr); TONEMAP, GAMMA and
# DITHER are split at spaces.
set -euo pipefail
[ $# -eq 10 ] || { echo "map.sbatch: usage: sbatch --array=... map.sbatch INPUT FIRST LAST CHUNK OUTPUT WORK TONEMAP GAMMA DITHER THREADS" >&2; exit 2; }
input=$1 first=$2 last=$3 chunk=$4 output=$5 work=$6 tonemap=$7 gamma=$8 dither=$9 threads=${10}
k=${SLURM_ARRAY_TASK_ID:?map.sbatch: not an array task (submit it with sbatch --array)}

# The frames of chunk k whose file (printf pattern $1) is missing, as a --frames list.
a=$((first + k * chunk)) b=$((first + (k + 1) * chunk - 1))
[ "$b" -le "$last" ] || b=$last
missing() {
    local f list=""
    for ((f = a; f <= b; f++)); do
        # shellcheck disable=SC2059  # the pattern is the format
        [ -e "$(printf "$1" "$f")" ] || list+=${list:+,}$f
    done
    printf '%s' "$list"
}
todo=$(missing "$output")
echo "map task $k, frames $a-$b: making ${todo:-nothing (all there)}"
[ -n "$todo" ] || exit 0

# hdrtonemap's messages go to the log as they come; hdrgamma's and hdrdither's
# after the pipeline, and only when every tool before them succeeded: when a
# tool fails on a frame, the ones after it only report the stream it left them
# ("empty input"), so the log holds the one line that names the frame.
err=$(mktemp -d "${TMPDIR:-/tmp}/hdrfilm-map-XXXXXX")
trap 'rm -rf "$err"' EXIT
set +e
# shellcheck disable=SC2086  # TONEMAP, GAMMA and DITHER hold several options
hdrtonemap $tonemap --threads "$threads" --stats-in "$work/shot.json" "$input" --frames "$todo" \
    | hdrgamma $gamma --threads "$threads" 2> "$err/gamma" \
    | hdrdither $dither --threads "$threads" -o "$output" 2> "$err/dither"
rc=("${PIPESTATUS[@]}")
set -e
[ "${rc[0]}" -eq 0 ] || exit "${rc[0]}"
cat "$err/gamma" >&2
[ "${rc[1]}" -eq 0 ] || exit "${rc[1]}"
cat "$err/dither" >&2
exit "${rc[2]}"
