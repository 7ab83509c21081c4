#!/usr/bin/env bash
# A farm bake under SLURM: one array task per chunk of frames, then the stitch as a job that
# depends on them all. Submit from the directory the paths are relative to (or give absolute
# paths); STAGE, OUT, FRAMES and CHUNK must be the same for both submissions:
#
#   frames=1001:1240 chunk=25
#   tasks=$(( (1240 - 1001 + 1 + chunk - 1) / chunk ))     # ceil(frames / chunk): 10 here
#   array=$(sbatch --parsable --array=0-$((tasks - 1)) examples/farm/bake.sbatch \
#       shot.usda /show/bakes/shot.usdc $frames $chunk --velocities)
#   sbatch --dependency=afterok:$array --kill-on-invalid-dep=yes examples/farm/bake.sbatch \
#       shot.usda /show/bakes/shot.usdc $frames $chunk --velocities
#
# Each array task bakes its chunk into a clip of its own (NAME.chunkKKKK.EXT beside OUT), written
# whole or not at all. If a task fails, the array fails, the stitch is cancelled (its dependency can
# never be met) and OUT is not written; once the cause is fixed, rerun just that task
# (`sbatch --array=K ...`) and submit the stitch again with --dependency=afterok on it.
# Extra arguments after CHUNK go to `curvenet bake` (e.g. --velocities, --step 0.25). $CURVENET
# names the curvenet binary (default: curvenet on PATH).
#SBATCH --job-name=curvenet-bake
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=curvenet-bake-%A_%a.out
set -euo pipefail

if (($# < 4)); then
    echo "usage: sbatch [--array=0-N] bake.sbatch STAGE OUT FRAMES CHUNK [bake options...]" >&2
    exit 2
fi
stage=$1 out=$2 frames=$3 chunk=$4
shift 4
curvenet="${CURVENET:-curvenet}"

if [[ -n ${SLURM_ARRAY_TASK_ID:-} ]]; then
    # One task of the array: chunk K only.
    exec "$curvenet" bake "$stage" -o "$out" --frames "$frames" --chunk "$chunk" \
        --chunk-index "$SLURM_ARRAY_TASK_ID" "$@"
else
    # The dependent job: the stitching layer and the clip manifest (refused while a chunk is missing).
    exec "$curvenet" bake "$stage" -o "$out" --frames "$frames" --chunk "$chunk" --stitch "$@"
fi
