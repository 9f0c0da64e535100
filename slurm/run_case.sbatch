#!/usr/bin/env bash
# One fdpetsc case as a batch job:   sbatch slurm/run_case.sbatch cases/X.yaml [run options]
# Without Slurm the same file runs:  bash slurm/run_case.sbatch cases/X.yaml [run options]
#   (ranks from FDPETSC_RANKS, default 1; PETSc options may follow, e.g. -snes_monitor).
#
# Resources: wires are the unit of distribution, so more ranks than wires idle. The MUMPS
# factorization dominates time and memory. Measured on one core with MUMPS LU
# (benchmarks/bench_newton.py --contact, /usr/bin/time -v): tensile braid (23k DOFs) 0.27 s
# per factorization, 0.40 GB peak; PED braid (173k DOFs) 3.1 s per factorization, 1.7 GB
# peak; the default LDLᵀ needs about 0.6–0.7× the time and half the factor memory. 4 GB per
# rank leaves room for both.
#SBATCH --job-name=fdpetsc
#SBATCH --ntasks=4
#SBATCH --cpus-per-task=1
#SBATCH --mem-per-cpu=4G
#SBATCH --time=04:00:00
#SBATCH --output=fdpetsc-%j.log
set -euo pipefail
scene=${1:?usage: sbatch slurm/run_case.sbatch SCENE.yaml [fdpetsc run options]}
shift
# Under sbatch this file runs from Slurm's spool: the checkout is where the job was submitted.
root=${SLURM_SUBMIT_DIR:-$(cd "$(dirname "$0")/.." && pwd)}
ranks=${SLURM_NTASKS:-${FDPETSC_RANKS:-1}}
case "$scene" in /*) ;; *) scene="$PWD/$scene" ;; esac
cd "$root"
echo "fdpetsc: $scene on $ranks rank(s), $(date -u +%FT%TZ), job ${SLURM_JOB_ID:-none}"
# `--np` starts mpirun with the settings this machine needs; inside a Slurm allocation
# Open MPI's mpirun takes its hosts from the allocation.
exec .venv/bin/fdpetsc run "$scene" --np "$ranks" "$@"
