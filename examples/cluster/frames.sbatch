#!/bin/bash
# One frame of an animation per task of a Slurm job array:
#   sbatch --array=1-24 frames.sbatch SCENE IMAGE [strahl render flags...]
# Task K writes IMAGE's name numbered NAME_000K.EXT. Resubmitted with --missing among the
# flags, tasks whose frame exists finish at once and only lost frames are rendered.
#SBATCH --job-name=strahl-frames
#SBATCH --cpus-per-task=1
#SBATCH --output=strahl-frames-%A_%a.log
set -euo pipefail
scene=$1 image=$2
shift 2
k=${SLURM_ARRAY_TASK_ID:?run as a job array}
# The test kills one task on purpose, as a node failure would.
if [[ "${STRAHL_FAIL_TASK:-}" == "$k" ]]; then kill -9 $$; fi
exec "${STRAHL:-strahl}" render "$scene" --frame "$k" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" -o "$image" --quiet "$@"
