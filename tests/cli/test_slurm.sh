#!/usr/bin/env bash
# The farm scripts (docs/examples/slurm, docs/farm.md) against a real Slurm: a
# single-node cluster started in the temporary folder by
# docs/examples/slurm/local-slurm (munged with its own key and socket,
# slurmctld and slurmd with their own config and ports, no cgroups), its
# daemons stopped by their ids at the end, on failure too.
#   1. An 8-frame shot (1001-1008) in chunks of 3: the PNGs byte-identical to
#      docs/examples/shot.mk's single-machine run, shot.json too; submitted
#      again with two PNGs deleted, exactly those two are made.
#   2. Frame 1005 unreadable: its statistics task fails with hdrtonemap's one
#      line naming the file, the other tasks succeed, the merge and the mapping
#      are cancelled; mended and submitted again, only the missing files are
#      made, and the PNGs are those of 1.
#   3. Frame 1007 unreadable when only its chunk's PNGs are missing: the map
#      task fails with that one line (hdrgamma's and hdrdither's "empty input"
#      kept out of the log), nothing else is made.
# When Slurm cannot be started here (not root, slurm-wlm or munge missing) it
# says so in one line and exits 77, which ctest shows as skipped, never as
# passed; with CI or HDRFILM_REQUIRE_SLURM set it fails instead.
#   tests/cli/test_slurm.sh BINDIR SOURCEDIR
set -u
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
BIN=$(cd "$1" && pwd)
SRC=$(cd "$2" && pwd)
FARM=$SRC/docs/examples/slurm
T=$(mktemp -d /tmp/hdrfilm-slurm-XXXXXX)
chmod 755 "$T"  # munged wants its socket's folders searchable by all
CLUSTER=$T/cluster
trap '"$FARM/local-slurm" stop "$CLUSTER" > /dev/null 2>&1; rm -rf "$T"' EXIT
trap 'exit 1' INT TERM
export PATH="$BIN:$PATH"
unset OCIO
cd "$T"

source "$HERE/lib.sh"

if ! started=$("$FARM/local-slurm" start "$CLUSTER" --watch $$ 2>&1); then
    why=$(printf '%s\n' "$started" | tail -1)
    if [ -n "${CI:-}${HDRFILM_REQUIRE_SLURM:-}" ]; then
        echo "FAIL: slurm: ${why#local-slurm: } (CI or HDRFILM_REQUIRE_SLURM is set: the farm test must run)" >&2
        exit 1
    fi
    echo "slurm: SKIPPED, the farm scripts were not run: ${why#local-slurm: }"
    exit 77
fi
export SLURM_CONF=$CLUSTER/slurm.conf

# The shot: 8 frames of different exposure, numbered 1001..1008.
mkdir -p shot
for i in 1 2 3 4 5 6 7 8; do
    oiiotool --nosoftwareattrib "$SRC/data/courtyard.exr" --resize 96x48 --mulc "$(echo "0.3 * $i" | bc -l)" \
        -d float --compression zip -o "shot/f.100$i.exr"
done
# The chain's options, in both runs; not the defaults, so they are seen to travel.
TONEMAP="--op drago03 --bias 0.8" DISPLAY_="--display Rec.1886" DITHER="--bits 8 --method tpdf"
make -s -f "$SRC/docs/examples/shot.mk" per-shot IN=shot OUT=ref \
    TONEMAP="$TONEMAP" DISPLAY="$DISPLAY_" DITHER="$DITHER" > /dev/null 2>&1
check "shot.mk made the reference" [ -f ref/o.1008.png ]

# submit INPUTDIR OUTDIR: submit-shot on frames 1001-1008, chunks of 3; the
# job ids in STATS, MERGE, MAP.
submit() {
    "$FARM/submit-shot" --chunk 3 --tonemap "$TONEMAP" --gamma "$DISPLAY_" --dither "$DITHER" \
        "$1/f.#.exr" 1001-1008 "$2/o.#.png" > ids.txt 2> submit.err
    STATS=$(awk '$1 == "stats" {print $2}' ids.txt)
    MERGE=$(awk '$1 == "merge" {print $2}' ids.txt)
    MAP=$(awk '$1 == "map" {print $2}' ids.txt)
    [[ $STATS =~ ^[0-9]+$ && $MERGE =~ ^[0-9]+$ && $MAP =~ ^[0-9]+$ ]] \
        || { cat ids.txt submit.err >&2; return 1; }
}
# finished: every job and array task of the last submission has ended, 60 s
# at most (false then, or when squeue fails).
finished() {
    local end=$((SECONDS + 60)) states
    while :; do
        states=$(squeue -h -t all -j "$STATS,$MERGE,$MAP" -o %T) || return 1
        printf '%s\n' "$states" | grep -qvxE 'COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY' || return 0
        [ $SECONDS -lt $end ] || { echo "jobs still running after 60 s: $states" >&2; return 1; }
        sleep 0.2
    done
}
# states JOB: "TASK STATE" lines of the job (TASK N/A for a job that is no array).
states() { squeue -h -t all -j "$1" -o '%K %T' | sort; }
all_completed() {
    local s
    s=$(squeue -h -t all -j "$STATS,$MERGE,$MAP" -o %T | sort -u)
    [ "$s" = COMPLETED ] || { echo "job states: $s" >&2; return 1; }
}
same_pngs() {  # same_pngs DIR: DIR's PNGs are ref's 8, byte for byte
    local i
    [ "$(ls "$1"/*.png | wc -l)" = 8 ] || return 1
    for i in 1 2 3 4 5 6 7 8; do cmp -s "ref/o.100$i.png" "$1/o.100$i.png" || return 1; done
}
snap() { stat -c '%n %i %y' "$1"/*.png "$1"/*.json 2> /dev/null | sort; }
# made BEFORE AFTER: the names of the files made (new or replaced) in between;
# lost: those replaced or gone.
made() { comm -13 <(printf '%s\n' "$1") <(printf '%s\n' "$2") | cut -d' ' -f1 | xargs -rn1 basename | sort | paste -sd' '; }
lost() { comm -23 <(printf '%s\n' "$1") <(printf '%s\n' "$2") | cut -d' ' -f1 | xargs -rn1 basename | sort | paste -sd' '; }
# tool_lines LOG: the lines of a task's log that are not the script's own.
tool_lines() { grep -vE '^(stats|map) task [0-9]+, |^merge, ' "$1"; }

# --- 1. the shot, chunks of 3 -------------------------------------------------
check "submit-shot prints the three job ids" submit shot farm
check "the jobs end within 60 s" finished
check "every task completed" all_completed
check "3 statistics tasks, 1 merge, 3 map tasks" \
    bash -c "[ \$(squeue -h -t all -j $STATS -o %K | wc -l) = 3 ] && [ \$(squeue -h -t all -j $MAP -o %K | wc -l) = 3 ]"
check "PNGs byte-identical to shot.mk's single-machine run" same_pngs farm
check "shot.json byte-identical to shot.mk's" cmp -s ref/shot.json farm/shot.json
check "the last chunk's task made its 2 frames" grep -qx "map task 2, frames 1007-1008: making 1007,1008" farm/logs/map-${MAP}_2.log
check "no temporary left in the output folder" bash -c "[ -z \"\$(ls -A farm | grep -vE '^(o\.100[1-8]\.png|st\.100[1-8]\.json|shot\.json|logs)$')\" ]"

before=$(snap farm)
rm farm/o.1002.png farm/o.1008.png
gone=$(snap farm)
check "re-submitted with two PNGs deleted" submit shot farm
check "the jobs end within 60 s" finished
check "every task completed" all_completed
after=$(snap farm)
check "re-submission made exactly the missing o.1002.png and o.1008.png" \
    bash -c "[ '$(made "$gone" "$after")' = 'o.1002.png o.1008.png' ] && [ -z '$(lost "$gone" "$after")' ]"
check "... with the same bytes" same_pngs farm
check "... and said so in the task logs" \
    bash -c "grep -qx 'stats task 1, frames 1004-1006: making nothing (all there)' farm/logs/stats-${STATS}_1.log \
             && grep -q '^merge, frames 1001-1008: making nothing' farm/logs/merge-$MERGE.log \
             && grep -qx 'map task 1, frames 1004-1006: making nothing (all there)' farm/logs/map-${MAP}_1.log"

# --- 2. an unreadable frame in the statistics pass -------------------------------
mkdir shot2; cp shot/*.exr shot2/
head -c 2000 shot/f.1005.exr > shot2/f.1005.exr
check "submitted with frame 1005 truncated" submit shot2 farm2
check "the jobs end within 60 s" finished
check "the statistics task of frames 1004-1006 failed, the others completed" \
    [ "$(states "$STATS" | paste -sd,)" = "0 COMPLETED,1 FAILED,2 COMPLETED" ]
check "the merge and the mapping were cancelled" \
    bash -c "[ \"\$(squeue -h -t all -j $MERGE,$MAP -o %T | sort -u)\" = CANCELLED ]"
log=farm2/logs/stats-${STATS}_1.log
check "the failed task's log: hdrtonemap's one line naming the frame's file" \
    bash -c "[ \$(grep -vcE '^stats task ' $log) = 1 ] && grep -qE '^hdrtonemap: .*/shot2/f\.1005\.exr: ' $log"
check "the other tasks' logs: their own line only" \
    bash -c "[ -z \"\$(grep -vhE '^stats task ' farm2/logs/stats-${STATS}_0.log farm2/logs/stats-${STATS}_2.log)\" ]"
check "no PNG made" bash -c "! ls farm2/*.png > /dev/null 2>&1"
tool_lines "$log" | sed 's/^/   the failed task says: /'

cp shot/f.1005.exr shot2/
want=""
for i in 1 2 3 4 5 6 7 8; do [ -e "farm2/st.100$i.json" ] || want+=" st.100$i.json"; done
before=$(snap farm2)
check "mended and re-submitted" submit shot2 farm2
check "the jobs end within 60 s" finished
check "every task completed" all_completed
after=$(snap farm2)
made_now=$(made "$before" "$after")
check "re-submission made only the missing statistics (${want# }), shot.json and the 8 PNGs" \
    bash -c "[ -z '$(lost "$before" "$after")' ] && [ '$made_now' = \
        '$(printf '%s\n' o.100{1..8}.png shot.json $want | sort | paste -sd' ')' ]"
check "... PNGs byte-identical to shot.mk's" same_pngs farm2

# --- 3. an unreadable frame in the mapping pass -----------------------------------
rm farm2/o.1007.png farm2/o.1008.png
head -c 2000 shot/f.1007.exr > shot2/f.1007.exr
before=$(snap farm2)
check "re-submitted with frame 1007 truncated and its chunk's PNGs deleted" submit shot2 farm2
check "the jobs end within 60 s" finished
check "statistics and merge completed (nothing to make), map task 2 failed" \
    [ "$(states "$STATS" | paste -sd,),$(states "$MERGE"),$(states "$MAP" | paste -sd,)" \
      = "0 COMPLETED,1 COMPLETED,2 COMPLETED,N/A COMPLETED,0 COMPLETED,1 COMPLETED,2 FAILED" ]
log=farm2/logs/map-${MAP}_2.log
check "the failed map task's log: hdrtonemap's one line naming the frame's file" \
    bash -c "[ \$(grep -vcE '^map task ' $log) = 1 ] && grep -qE '^hdrtonemap: .*/shot2/f\.1007\.exr: ' $log"
tool_lines "$log" | sed 's/^/   the failed task says: /'
check "nothing made, nothing replaced" [ "$(snap farm2)" = "$before" ]

# --- the cluster stopped by its daemons' ids --------------------------------------
pids=$(cat "$CLUSTER"/*.pid)
"$FARM/local-slurm" stop "$CLUSTER"
check "munged, slurmctld and slurmd stopped" bash -c "for p in $(echo $pids); do ! kill -0 \$p 2> /dev/null || exit 1; done"
finish slurm
