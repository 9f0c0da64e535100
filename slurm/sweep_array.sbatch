#!/usr/bin/env bash
# The points of a sweep as a job array:  sbatch --array=0-<N-1> slurm/sweep_array.sbatch OUT [options]
# Without Slurm the same file runs:      bash slurm/sweep_array.sbatch OUT [options]
#   OUT is a sweep directory written by `fdpetsc sweep SWEEP.yaml --slurm --out OUT`, which also
#   writes OUT/sweep.sbatch: this script with the array range and ranks filled in (submit that).
#   Array task i runs point i (OUT/points/NNNN, in order) on SLURM_NTASKS ranks (without Slurm:
#   FDPETSC_RANKS, default 1); options after OUT go to every `fdpetsc run` (PETSc options).
#   Without an array task id every point runs, one after another, and then
#   `fdpetsc sweep --gather OUT` writes OUT/sweep.csv; after an array, run that yourself
#   (or queue it: sbatch --dependency=afterany:JOBID --wrap "fdpetsc sweep --gather OUT").
#   Each point gets the files a local `fdpetsc sweep` writes (docs/sweep.md): run.log and run.err
#   (stdout and stderr of fdpetsc run), out/ and, when the run has ended, exit_status.
#
# Resources are those of one point (one array task = one fdpetsc run, slurm/run_case.sbatch):
# wires are the unit of distribution, so more ranks than wires idle; the MUMPS factorization dominates time
# and memory (tensile braid, 23k DOFs: 0.40 GB peak; PED braid, 173k DOFs: 1.7 GB peak, one
# core). 4 GB per rank leaves room for both. Limit concurrent tasks with --array=0-<N-1>%J.
#SBATCH --job-name=fdpetsc-sweep
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=4G
#SBATCH --time=04:00:00
#SBATCH --output=fdpetsc-sweep-%A_%a.log
set -euo pipefail
sweep=${1:?usage: sbatch --array=0-<N-1> slurm/sweep_array.sbatch SWEEP_DIR [fdpetsc run options]}
shift
# Under sbatch this file runs from Slurm's spool: the checkout is FDPETSC_ROOT (set by
# OUT/sweep.sbatch) or where the job was submitted.
root=${FDPETSC_ROOT:-${SLURM_SUBMIT_DIR:-$(cd "$(dirname "$0")/.." && pwd)}}
ranks=${SLURM_NTASKS:-${FDPETSC_RANKS:-1}}
case "$sweep" in /*) ;; *) sweep="$PWD/$sweep" ;; esac
fdpetsc="$root/.venv/bin/fdpetsc"
if [ ! -f "$sweep/sweep.json" ]; then
  echo "sweep_array: $sweep is not a sweep directory (no sweep.json);" \
       "write one with: fdpetsc sweep SWEEP.yaml --slurm --out $sweep" >&2
  exit 2
fi
points=("$sweep"/points/*/)

run_point() {  # the files fdpetsc.variants.run_variant writes for a local run
  local dir=${1%/} status=0
  shift
  rm -f "$dir/exit_status"
  echo "fdpetsc: $dir on $ranks rank(s), $(date -u +%FT%TZ), job ${SLURM_JOB_ID:-none}"
  "$fdpetsc" run "$dir/scene.yaml" --np "$ranks" "$@" >"$dir/run.log" 2>"$dir/run.err" || status=$?
  echo "$status" >"$dir/exit_status"
  echo "fdpetsc: $dir exit status $status"
  return "$status"
}

if [ -n "${SLURM_ARRAY_TASK_ID:-}" ]; then
  task=$SLURM_ARRAY_TASK_ID
  if [ "$task" -ge "${#points[@]}" ]; then
    echo "sweep_array: array task $task, but $sweep has ${#points[@]} points (0-$((${#points[@]} - 1)))" >&2
    exit 2
  fi
  run_point "${points[$task]}" "$@"
else
  for p in "${points[@]}"; do
    run_point "$p" "$@" || true  # a failed point does not stop the others
  done
  exec "$fdpetsc" sweep --gather "$sweep"
fi
