#!/bin/bash
# A Slurm job array that bakes a bumpbake scene: one array task per shard.
#
#   sbatch --array=0-7 --export=ALL,SCENE=/shared/assets/scene.toml contrib/slurm/bake-scene.sbatch
#
# Each task bakes shard $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_TASK_COUNT (shards are balanced by
# texels; `bumpbake batch SCENE --plan-shards N` shows the split), writes into the scene's
# shared output tree (atomic renames only, no lock file, no two shards on one output), and
# writes its own report. A re-submitted array skips what earlier runs finished. Afterwards:
#
#   bumpbake batch "$SCENE" --merge-reports "$REPORTS" --json "$REPORTS/merged.json"
#
# Environment: SCENE (required), REPORTS (default: reports/ beside the scene), BUMPBAKE (the
# binary, default: bumpbake on PATH), BUMPBAKE_DEVICE (a device index, if needed).
#SBATCH --job-name=bumpbake
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --output=bumpbake-%A_%a.log
## On clusters with GPUs, ask for one per task:
##SBATCH --gres=gpu:1
set -euo pipefail
: "${SCENE:?set SCENE to the scene file (sbatch --export=ALL,SCENE=...)}"
REPORTS=${REPORTS:-$(dirname "$SCENE")/reports}
BUMPBAKE=${BUMPBAKE:-bumpbake}
mkdir -p "$REPORTS"
exec "$BUMPBAKE" batch "$SCENE" --shard-from-env --json "$REPORTS/shard-{shard}.json" -q
