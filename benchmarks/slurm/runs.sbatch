#!/bin/bash
# runs.sbatch — sbatch --array=1-40 benchmarks/slurm/runs.sbatch scenes/d10.ron
#SBATCH --cpus-per-task=1 --mem=500M --time=01:00:00
intruder run "$1" --seed "$SLURM_ARRAY_TASK_ID" --out "output/$(basename "$1" .ron)/seed-$SLURM_ARRAY_TASK_ID" \
    --resume --log --no-figures
