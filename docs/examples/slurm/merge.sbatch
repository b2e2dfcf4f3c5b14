#!/usr/bin/env bash
#SBATCH --job-name=hdrfilm-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=hdrfilm-merge-%j.log
# Pass 2 of a shot on a Slurm cluster (docs/farm.md): the shot's statistics,
# merged from the per-frame files of pass 1 without reading an image,
#   hdrtonemap --stats-in 'WORK/st.%04d.json' --frames FIRST-LAST --stats-out WORK/shot.json
# made when shot.json is missing or older than one of them.  submit-shot
# submits it as
#   sbatch --dependency=afterok:<pass 1> merge.sbatch FIRST LAST WORK
set -euo pipefail
[ $# -eq 3 ] || { echo "merge.sbatch: usage: sbatch merge.sbatch FIRST LAST WORK" >&2; exit 2; }
first=$1 last=$2 work=$3
stats=$work/st.%04d.json shot=$work/shot.json

stale=""
if [ -e "$shot" ]; then
    for ((f = first; f <= last; f++)); do
        # shellcheck disable=SC2059  # the pattern is the format
        [ "$(printf "$stats" "$f")" -nt "$shot" ] && { stale=1; break; }
    done
else
    stale=1
fi
if [ -z "$stale" ]; then
    echo "merge, frames $first-$last: making nothing ($shot is newer than every st file)"
    exit 0
fi
echo "merge, frames $first-$last: making $shot"
exec hdrtonemap --stats-in "$stats" --frames "$first-$last" --stats-out "$shot"
