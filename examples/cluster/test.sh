#!/bin/bash
# The cluster check `.ci/run` runs: whitted at 2560x1920 as 16 tiles on a one-node Slurm
# (sbatch --wait, a job array), merged and compared byte for byte with a direct render; then
# one task killed on purpose, merge naming its tile, the tile resubmitted alone and the image
# completed; then 4 frames of an animation as a job array in three number types, one task
# killed and the batch rerun with --missing; then tiles and frames through GNU parallel.
# Starts and stops the daemons itself.
# Needs root, slurm-wlm, munge and parallel (apt), and a release build of strahl ($STRAHL, or
# target/release/strahl).
set -euo pipefail
if [[ $(id -u) -ne 0 ]]; then
  echo "examples/cluster/test.sh starts Slurm's daemons and needs root" >&2
  exit 1
fi
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
export STRAHL="${STRAHL:-$root/target/release/strahl}"
scene="$root/scenes/whitted.toml"
size=(--width 2560 --height 1920)
work=$(mktemp -d /tmp/strahl-cluster.XXXXXX)
chmod 755 "$work"
cleanup() {
  "$here/slurm-local.sh" stop || true
  rm -rf "$work"
}
trap cleanup EXIT
cd "$work"

"$STRAHL" render "$scene" "${size[@]}" -o direct.png --quiet

echo "== Slurm: 16 tiles as a job array, then a merge job that depends on it"
"$here/slurm-local.sh" start
mkdir parts
jobs=$(sbatch --parsable --wait --array=0-15 "$here/tiles.sbatch" "$scene" 4x4 "$work/parts" "${size[@]}")
merge=$(sbatch --parsable --wait --dependency="afterok:$jobs" "$here/merge.sbatch" "$work/parts" "$work/slurm.png")
cmp direct.png slurm.png
echo "merged image (jobs $jobs, $merge) is byte-identical to the direct render (${SECONDS} s so far)"

echo "== Slurm: task 7 killed; merge names it; resubmitted alone"
rm -rf parts && mkdir parts
STRAHL_FAIL_TASK=7 sbatch --parsable --wait --export=ALL --array=0-15 "$here/tiles.sbatch" \
  "$scene" 4x4 "$work/parts" "${size[@]}" > /dev/null || true
if "$STRAHL" merge parts/tile-*.part -o broken.png 2> merge.err; then
  echo "merge accepted 15 of 16 tiles" >&2
  exit 1
fi
grep -q "tiles 7 of the 4x4 grid are missing" merge.err || { cat merge.err >&2; exit 1; }
test ! -e broken.png
echo "merge: $(cat merge.err)"
sbatch --parsable --wait --array=7 "$here/tiles.sbatch" "$scene" 4x4 "$work/parts" "${size[@]}" > /dev/null
"$STRAHL" merge parts/tile-*.part -o resumed.png
cmp direct.png resumed.png
echo "tile 7 resubmitted: the image is complete and byte-identical (${SECONDS} s so far)"

echo "== Slurm: 4 frames of an animation as a job array; task 3 killed; rerun with --missing"
anim="$root/scenes/orbit.toml"
small=(--width 320 --height 240)
mkdir direct-frames slurm-frames
for precision in f32 f64 fixed; do
  "$STRAHL" render "$anim" --frames 1..4 "${small[@]}" --precision "$precision" \
    -o "direct-frames/$precision.png" --quiet
done
STRAHL_FAIL_TASK=3 sbatch --parsable --wait --export=ALL --array=1-4 "$here/frames.sbatch" \
  "$anim" "$work/slurm-frames/orbit.png" "${small[@]}" > /dev/null || true
test ! -e slurm-frames/orbit_0003.png
test "$(ls slurm-frames | wc -l)" -eq 3
sbatch --parsable --wait --array=1-4 "$here/frames.sbatch" "$anim" "$work/slurm-frames/orbit.png" \
  "${small[@]}" --missing > /dev/null
for k in 0001 0002 0003 0004; do
  cmp "direct-frames/f32_$k.png" "slurm-frames/orbit_$k.png"
done
# The other two number types as two arrays at once.
for precision in f64 fixed; do
  sbatch --parsable --wait --array=1-4 "$here/frames.sbatch" "$anim" \
    "$work/slurm-frames/$precision.png" "${small[@]}" --precision "$precision" > /dev/null &
done
wait
for precision in f64 fixed; do
  for k in 0001 0002 0003 0004; do
    cmp "direct-frames/${precision}_$k.png" "slurm-frames/${precision}_$k.png"
  done
done
echo "4 frames in f32, f64 and fixed point are byte-identical to a direct --frames render; frame 3 was rerendered alone (${SECONDS} s so far)"
"$here/slurm-local.sh" stop

echo "== GNU parallel: 16 tiles on the local cores"
"$here/parallel.sh" "$scene" 4x4 parallel.png -j "$(nproc)" -- "${size[@]}"
cmp direct.png parallel.png
echo "merged image is byte-identical to the direct render"

echo "== the commands strahl jobs prints (their GNU parallel line), run as printed"
rm -rf parts
line=$("$STRAHL" jobs "$scene" --tiles 4x4 -o jobs.png -- "${size[@]}" | grep '^mkdir -p parts && seq')
bash -c "$line"
cmp direct.png jobs.png
echo "merged image is byte-identical to the direct render"

echo "== the commands strahl jobs --frames prints (their GNU parallel line), run as printed"
mkdir parallel-frames
line=$("$STRAHL" jobs "$anim" --frames 1..4 -o parallel-frames/orbit.png -- "${small[@]}" | grep '^seq')
bash -c "$line"
for k in 0001 0002 0003 0004; do
  cmp "direct-frames/f32_$k.png" "parallel-frames/orbit_$k.png"
done
echo "4 frames are byte-identical to the direct render"
