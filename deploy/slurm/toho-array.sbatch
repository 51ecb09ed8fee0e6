#!/bin/bash
# A Slurm array job: one shard of a requests file per array task, all writing into one shared
# output folder (docs/BATCH.md). Resubmitting the same job with the same folder finishes what
# a killed or failed task left: --resume skips every request manifest.jsonl vouches for.
#
#   sbatch --array=0-15 deploy/slurm/toho-array.sbatch requests.jsonl /shared/out [toho flags...]
#
#SBATCH --job-name=toho
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=toho-%A_%a.log
set -euo pipefail
requests=${1:?usage: sbatch --array=0-N deploy/slurm/toho-array.sbatch REQUESTS.jsonl OUT_DIR [flags]}
out=${2:?usage: sbatch --array=0-N deploy/slurm/toho-array.sbatch REQUESTS.jsonl OUT_DIR [flags]}
shift 2
toho=${TOHO:-toho}
task=${SLURM_ARRAY_TASK_ID:?not an array job: submit with --array}
tasks=${SLURM_ARRAY_TASK_COUNT:?not an array job: submit with --array}
# Every shard's requests keep their ids (the line numbers), so latents, names and bytes are
# those of a one-process run; OMP threads follow the allocation.
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-2}
exec "$toho" generate --requests "$requests" --out "$out" --shard "$task/$tasks" --resume --quiet "$@"
