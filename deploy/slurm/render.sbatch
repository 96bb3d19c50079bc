#!/bin/bash
# A Slurm array job rendering one shard of a frame range per task with limner.
#
#   sbatch --array=0-3 deploy/slurm/render.sbatch \
#       scene.glb --frames 0..48 --fps 24 --size 1280x720 -o /shared/out/
#   limner assemble /shared/out --check -o /shared/out/anim.gif
#
# Everything after the script's name goes to `limner render`. Each task finds its shard
# from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT, renders it with --resume (a
# requeued or re-submitted task redoes only its missing frames) and writes
# OUT/manifest-<shard>.json. The output directory must be on a file system all nodes share.
#
# Environment (passed through by sbatch's default --export=ALL):
#   LIMNER         the limner binary (default: limner on PATH)
#   LIMNER_SHARDS  the shard count; set it to re-submit some shards of an earlier array:
#                  the array ids are then the shard indices, e.g. shard 1 of 4 again:
#                  LIMNER_SHARDS=4 sbatch --array=1 deploy/slurm/render.sbatch ...
#
#SBATCH --job-name=limner-render
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#SBATCH --output=limner-render-%A_%a.out
#SBATCH --requeue
set -euo pipefail

args=(render --resume --threads "${SLURM_CPUS_PER_TASK:-1}")
if [[ -n "${LIMNER_SHARDS:-}" ]]; then
    args+=(--shards "$LIMNER_SHARDS")
fi
echo "limner-render: job ${SLURM_ARRAY_JOB_ID:-?} task ${SLURM_ARRAY_TASK_ID:-?} on $(hostname -s)"
exec "${LIMNER:-limner}" "${args[@]}" "$@"
