"""Process environment the Debian PETSc/Open MPI stack needs, set before petsc4py loads.

Debian's petsc4py locates PETSc through PETSC_DIR; Open MPI refuses to start as root unless
told it may. Users should not have to know either, so importing fdpetsc sets both when unset.

numba's on-disk cache (``cache=True``) is checked against the source file of the cached
function only: a kernel that calls an ``@njit`` function of another module keeps the callee's
old code after that module changes (the tube-contact kernel kept the old stepwise radius
field, reading a new parameter layout). So NUMBA_CACHE_DIR, when unset, is a directory named
by a digest of all of fdpetsc's sources: any change to them starts a fresh cache.
"""
import glob
import hashlib
import os
import sys

PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))


def _debian_petsc_dir():
    candidates = sorted(glob.glob("/usr/lib/petscdir/petsc*/x86_64-linux-gnu-real"))
    return candidates[-1] if candidates else None


def source_digest(package_dir=PACKAGE_DIR):
    """SHA-256 (16 hex digits) of the package's .py files: their relative paths and bytes."""
    h = hashlib.sha256()
    for root, dirs, files in os.walk(package_dir):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(f for f in files if f.endswith(".py")):
            path = os.path.join(root, name)
            h.update(os.path.relpath(path, package_dir).encode())
            with open(path, "rb") as f:
                h.update(f.read())
    return h.hexdigest()[:16]


def numba_cache_dir(package_dir=PACKAGE_DIR):
    """The kernels' cache of these sources: beside them if writable, else in the user's
    cache directory."""
    base = os.path.join(package_dir, "__pycache__")
    writable = os.access(base if os.path.isdir(base) else package_dir, os.W_OK)
    if not writable:
        base = os.path.join(os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")),
                            "fdpetsc")
    return os.path.join(base, "numba", source_digest(package_dir))


def configure_environment(environ=os.environ):
    """Fill in PETSC_DIR, the Open MPI run-as-root switches and NUMBA_CACHE_DIR when they
    are missing."""
    if "NUMBA_CACHE_DIR" not in environ:
        environ["NUMBA_CACHE_DIR"] = numba_cache_dir()
        if environ is os.environ and "numba" in sys.modules:  # numba read its config already
            sys.modules["numba"].core.config.reload_config()
    if "PETSC_DIR" not in environ:
        petsc_dir = _debian_petsc_dir()
        if petsc_dir:
            environ["PETSC_DIR"] = petsc_dir
    # Debian's petsc4py.pth reads PETSC_DIR when the interpreter starts, which is too late
    # for a PETSC_DIR set here: put petsc4py on the path directly.
    if "PETSC_DIR" in environ:
        site = os.path.join(environ["PETSC_DIR"], "lib", "python3", "dist-packages")
        if os.path.isdir(site) and site not in sys.path:
            sys.path.append(site)
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return environ
