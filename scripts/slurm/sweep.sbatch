#!/bin/bash
# One cell of a cavebench sweep per Slurm array task:
#   cavebench sweep SCENARIO --plan --out DIR        # writes DIR/plan.json, prints the --array range
#   sbatch --array=0-<N-1> scripts/slurm/sweep.sbatch DIR/plan.json [CAVEBENCH]
#   cavebench collect DIR                            # DIR/results.csv, DIR/manifest.json
# Each task runs `cavebench run-cell PLAN $SLURM_ARRAY_TASK_ID`, which writes DIR/cells/<id>/ (a run
# directory, or failed.json with the reason). The cavebench binary is the second argument, else
# $CAVEBENCH, else `cavebench` on the PATH. DIR must be on a file system the nodes share.
#SBATCH --job-name=cavebench-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=cavebench-sweep-%A_%a.out
set -euo pipefail
plan=${1:?usage: sbatch --array=0-N scripts/slurm/sweep.sbatch PLAN [CAVEBENCH]}
cavebench=${2:-${CAVEBENCH:-cavebench}}
: "${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=...}"
echo "cavebench-sweep: job ${SLURM_ARRAY_JOB_ID:-?} task ${SLURM_ARRAY_TASK_ID} on $(hostname -s)"
exec "$cavebench" run-cell "$plan" "$SLURM_ARRAY_TASK_ID"
