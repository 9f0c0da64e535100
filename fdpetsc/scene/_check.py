"""Small validators for the scene parser: every one takes the value and its key path.

Each raises :class:`SceneError` naming the path on the first problem it sees.
"""
import difflib
import math
import os
import re
import reprlib

__all__ = ["SceneError", "join", "index", "mapping", "keys", "number", "integer", "boolean",
           "string", "choice", "vector", "name", "writable_dir", "NAME_RE", "INT_MAX"]

NAME_RE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_\-]*$")
# Largest integer of any key: counts become PETSc indices and options (PetscInt is 32-bit).
INT_MAX = 2**31 - 1


class SceneError(Exception):
    """Bad scene input. ``path`` is the key path (``beams[0].section.radius``; ``""`` for the
    file or document as a whole), ``message`` what is wrong, ``file`` the scene file (or None).
    ``str(err)`` is ``"path: message"``."""

    def __init__(self, path, message, file=None):
        self.path = path
        self.message = message
        self.file = file
        super().__init__(f"{path}: {message}" if path else message)


def join(path, key):
    return f"{path}.{key}" if path else str(key)


def index(path, i):
    return f"{path}[{i}]"


def _kind(v):
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, (int, float)):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, (list, tuple)):
        return "a list"
    if isinstance(v, dict):
        return "a mapping"
    return type(v).__name__


def _show(v):
    try:
        r = repr(v)
    except (RecursionError, ValueError):  # deeply nested, or an int of > 4300 digits
        try:
            r = reprlib.repr(v)  # the outer levels only
        except ValueError:
            r = f"<{type(v).__name__} too large to print>"
    return r if len(r) <= 60 else r[:57] + "..."


def mapping(v, path, what="a mapping"):
    if not isinstance(v, dict):
        raise SceneError(path, f"must be {what} (got {_kind(v)} {_show(v)})")
    for k in v:
        if not isinstance(k, str):
            raise SceneError(join(path, k), f"keys must be strings (got {_kind(k)} {_show(k)})")
    return v


def keys(d, path, allowed, required=()):
    """Unknown keys (with a did-you-mean) and missing required keys."""
    allowed = list(allowed)
    for k in d:
        if k not in allowed:
            close = difflib.get_close_matches(k, allowed, n=1, cutoff=0.6)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise SceneError(join(path, k),
                             f"unknown key{hint}; allowed here: {', '.join(allowed)}")
    for k in required:
        if k not in d:
            raise SceneError(join(path, k), "required key is missing")


def number(v, path, gt=None, ge=None, lt=None, le=None):
    """A finite float. ints are accepted; bools are not; numeric strings ('1e7') are parsed."""
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise SceneError(path, f"must be a number (got {_kind(v)} {_show(v)})")
    if isinstance(v, str):
        try:
            x = float(v.strip())
        except ValueError:
            raise SceneError(path, f"must be a number (got string {_show(v)})") from None
    else:
        try:
            x = float(v)
        except OverflowError:  # an int beyond the float range
            x = math.inf
    if not math.isfinite(x):
        raise SceneError(path, f"must be a finite number (got {_show(v)})")
    if gt is not None and not x > gt:
        raise SceneError(path, f"must be > {gt} (got {x!r})")
    if ge is not None and not x >= ge:
        raise SceneError(path, f"must be >= {ge} (got {x!r})")
    if lt is not None and not x < lt:
        raise SceneError(path, f"must be < {lt} (got {x!r})")
    if le is not None and not x <= le:
        raise SceneError(path, f"must be <= {le} (got {x!r})")
    return x


def integer(v, path, ge=None, le=INT_MAX):
    """An int (bools, floats and strings are rejected, 2.0 included: counts are integers)."""
    if isinstance(v, bool) or not isinstance(v, int):
        raise SceneError(path, f"must be an integer (got {_kind(v)} {_show(v)})")
    if ge is not None and v < ge:
        raise SceneError(path, f"must be >= {ge} (got {_show(v)})")
    if v > le:
        raise SceneError(path, f"must be <= {le} (got {_show(v)})")
    return int(v)


def boolean(v, path):
    if not isinstance(v, bool):
        raise SceneError(path, f"must be true or false (got {_kind(v)} {_show(v)})")
    return v


def string(v, path):
    if not isinstance(v, str) or not v:
        raise SceneError(path, f"must be a non-empty string (got {_kind(v)} {_show(v)})")
    return v


def choice(v, path, choices):
    if not isinstance(v, str) or v not in choices:
        close = difflib.get_close_matches(v, choices, n=1, cutoff=0.6) if isinstance(v, str) else []
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise SceneError(path, f"must be one of {', '.join(choices)} (got {_show(v)}){hint}")
    return v


def name(v, path):
    if not isinstance(v, str) or not NAME_RE.match(v):
        raise SceneError(path, "must be a name of letters, digits, '_' or '-' "
                               f"(got {_kind(v)} {_show(v)})")
    return v


def vector(v, path, n=3, nullable=False, nonzero=False):
    """A list of n numbers (entries may be null when ``nullable``) → tuple."""
    if not isinstance(v, (list, tuple)):
        raise SceneError(path, f"must be a list of {n} numbers (got {_kind(v)} {_show(v)})")
    if len(v) != n:
        raise SceneError(path, f"must have {n} entries (got {len(v)})")
    out = tuple(None if (nullable and x is None) else number(x, index(path, i))
                for i, x in enumerate(v))
    if nonzero and all(x == 0.0 for x in out):
        raise SceneError(path, "must not be the zero vector")
    return out


def writable_dir(v, path):
    """An absolute directory path that is a writable directory or can be created: its nearest
    existing ancestor is a writable directory and the names to create are not too long.
    Nothing is created (a bad input must leave no trace)."""
    try:
        os.fsencode(v)
    except UnicodeEncodeError:
        raise SceneError(path, f"is not a valid file name (got {_show(v)})") from None
    if "\0" in v:
        raise SceneError(path, f"must not contain a NUL character (got {_show(v)})")
    existing, new = v, []
    while not os.path.lexists(existing):  # lexists: a dangling symlink is not creatable
        existing, tail = os.path.split(existing)
        new.append(tail)
    if not os.path.isdir(existing):
        raise SceneError(path, f"'{existing}' exists and is not a directory")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise SceneError(path, f"cannot create or write the output directory: '{existing}' "
                               "is not writable")
    limit = os.pathconf(existing, "PC_NAME_MAX")
    for part in new:
        if len(os.fsencode(part)) > limit:
            raise SceneError(path, f"the name {_show(part)} is longer than {limit} bytes")
    return v
