"""Largest and smallest value over the ranks (collective), for the per-rank figures of the
solver and the Terms. mpi4py is imported on first use, after PETSc has initialized MPI."""


def global_max(mpi_comm, value):
    """max over the ranks of ``value`` (an mpi4py communicator, e.g. ``comm.tompi4py()``)."""
    from mpi4py import MPI

    return mpi_comm.allreduce(value, op=MPI.MAX)


def global_min(mpi_comm, value):
    """min over the ranks of ``value``."""
    from mpi4py import MPI

    return mpi_comm.allreduce(value, op=MPI.MIN)
