#!/usr/bin/env bash
#SBATCH --job-name=hdrfilm-stats
#SBATCH --cpus-per-task=1
#SBATCH --output=hdrfilm-stats-%A_%a.log
# Pass 1 of a shot on a Slurm cluster (docs/farm.md), an array job: task k
# writes the per-frame statistics of chunk k,
#   hdrtonemap TONEMAP INPUT --frames <the chunk's> --stats-out WORK/st.%04d.json
# one stream over the chunk, for the frames whose statistics file is missing.
# submit-shot submits it as
#   sbatch --array=0-<chunks - 1> stats.sbatch INPUT FIRST LAST CHUNK WORK TONEMAP THREADS
# INPUT is a printf pattern (f.%04d.exr); TONEMAP is split at spaces.
set -euo pipefail
[ $# -eq 7 ] || { echo "stats.sbatch: usage: sbatch --array=... stats.sbatch INPUT FIRST LAST CHUNK WORK TONEMAP THREADS" >&2; exit 2; }
input=$1 first=$2 last=$3 chunk=$4 work=$5 tonemap=$6 threads=$7
k=${SLURM_ARRAY_TASK_ID:?stats.sbatch: not an array task (submit it with sbatch --array)}
stats=$work/st.%04d.json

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
todo=$(missing "$stats")
echo "stats task $k, frames $a-$b: making ${todo:-nothing (all there)}"
[ -n "$todo" ] || exit 0
# shellcheck disable=SC2086  # TONEMAP holds several options
exec hdrtonemap $tonemap --threads "$threads" "$input" --frames "$todo" --stats-out "$stats"
