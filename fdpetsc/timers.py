"""Wall-clock accounting per phase of a run (the ``wall_s`` object of run.json)."""
import time
from contextlib import contextmanager

PHASES = ("assembly", "contact_search", "contact_evaluation", "step_limits", "linear_solve",
          "output")


class Timers:
    """Seconds per phase, exclusive: a section inside another counts for its own phase
    only, so that the phases add up to at most the total (the step limits evaluate contact
    inside SNES, whose own remaining time is the linear solve)."""

    def __init__(self):
        self.seconds = {p: 0.0 for p in PHASES}
        self.start = time.perf_counter()
        self._inner = []  # per open section: the seconds of the sections nested in it

    @contextmanager
    def section(self, phase):
        t0 = time.perf_counter()
        self._inner.append(0.0)
        try:
            yield
        finally:
            elapsed = time.perf_counter() - t0
            nested = self._inner.pop()
            self.seconds[phase] = self.seconds.get(phase, 0.0) + elapsed - nested
            if self._inner:
                self._inner[-1] += elapsed

    def summary(self):
        out = dict(self.seconds)
        out["total"] = time.perf_counter() - self.start
        return out
