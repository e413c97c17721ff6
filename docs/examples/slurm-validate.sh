#!/bin/bash
# Slurm job array for `cargo xtask validate`: one shard per array task, then a merge job that runs
# after every task has finished (afterok) and writes the summary of the whole matrix.
#
#   cargo build --release --locked -p xtask                      # once, before submitting
#   sbatch docs/examples/slurm-validate.sh                       # 8 shards of validation/default.toml
#   SPEC=my.toml SHARDS=16 sbatch --array=1-16 docs/examples/slurm-validate.sh
#
# Submit from the repository root (a checkout on a shared file system). The array size (--array)
# and SHARDS must agree. Every task runs the same prebuilt binary, so the records are the ones an
# unsharded run of that binary writes.
#SBATCH --job-name=rollnash-validate
#SBATCH --array=1-8
#SBATCH --cpus-per-task=4
#SBATCH --time=00:30:00
#SBATCH --output=results/slurm/validate-%A_%a.out

set -euo pipefail
SPEC=${SPEC:-validation/default.toml}
SHARDS=${SHARDS:-8}
OUT=${OUT:-results/validate-shards}
BIN=target/release/xtask

mkdir -p results/slurm "$OUT"

if [ "${SLURM_ARRAY_TASK_COUNT:-$SHARDS}" != "$SHARDS" ]; then
    echo "array has ${SLURM_ARRAY_TASK_COUNT} tasks but SHARDS=$SHARDS" >&2
    exit 2
fi

if [ ! -x "$BIN" ]; then
    echo "$BIN not found: run 'cargo build --release --locked -p xtask' before sbatch" >&2
    exit 2
fi

K=${SLURM_ARRAY_TASK_ID}
# Use the cores Slurm gave this task; the progress bar is hidden (not a terminal).
RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1} \
    "$BIN" validate "$SPEC" --shard "$K/$SHARDS" --out "$OUT/shard-$K"

# No task knows it is the last one, so the merge is a separate job, submitted once (by task 1),
# that starts when every task of the array has succeeded (afterok on the array job id).
if [ "$K" = "1" ]; then
    sbatch --dependency=afterok:${SLURM_ARRAY_JOB_ID} --job-name=rollnash-validate-merge \
        --output=results/slurm/validate-merge-%j.out --wrap \
        "$BIN validate merge $OUT/shard-* --out results/validate"
fi
