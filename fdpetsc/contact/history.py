"""Per-pair history of beam-to-beam contact: arrays keyed by the element pair's key
e1 · n_el + e2, kept sorted, of the values a pair's last converged evaluation left (history
normal, closest point) for the next step."""
import numpy as np


class PairHistory:
    """Sorted keys and one array per field, rows aligned with the keys.

    fields : name → (shape of one row, value of a pair without history)."""

    def __init__(self, fields):
        self.fields = dict(fields)
        self.version = 0  # counts the changes: an evaluation kept for reuse names the one it read
        self.key = np.zeros(0, dtype=np.int64)
        self.values = {name: np.full((0, *shape), fill)
                       for name, (shape, fill) in self.fields.items()}

    def lookup(self, keys):
        """(has (k,), {name: (k, …)}) for the pair keys ``keys``: whether each has a history,
        and its rows (the fill value where it has none)."""
        keys = np.asarray(keys, dtype=np.int64)
        if not self.key.size:
            return np.zeros(keys.size, bool), {
                name: np.full((keys.size, *shape), fill)
                for name, (shape, fill) in self.fields.items()}
        pos = np.minimum(np.searchsorted(self.key, keys), self.key.size - 1)
        has = self.key[pos] == keys
        out = {}
        for name, (shape, fill) in self.fields.items():
            mask = has.reshape((-1,) + (1,) * len(shape))
            out[name] = np.where(mask, self.values[name][pos], fill)
        return has, out

    def store(self, keys, **rows):
        """Set the rows of ``keys`` (unique), adding the keys that are new."""
        keys = np.asarray(keys, dtype=np.int64)
        self.version += 1
        pos = np.searchsorted(self.key, keys)
        known = np.zeros(keys.size, bool)
        if self.key.size:
            known = self.key[np.minimum(pos, self.key.size - 1)] == keys
        for name in self.fields:
            self.values[name][pos[known]] = rows[name][known]
        if (~known).any():
            key = np.concatenate([self.key, keys[~known]])
            order = np.argsort(key)
            self.key = key[order]
            for name in self.fields:
                self.values[name] = np.concatenate(
                    [self.values[name], rows[name][~known]])[order]

    def retain(self, keys):
        """Keep only the rows of ``keys``: the others' pairs left the candidates (their wires
        came apart farther than the search margin), and a history kept while a pair is away
        is stale when it comes back, its wires having moved around each other meanwhile."""
        self._keep(np.isin(self.key, keys))

    def discard(self, keys):
        """Remove the rows of ``keys`` (those without a row are ignored)."""
        self._keep(~np.isin(self.key, keys))

    def _keep(self, mask):
        self.version += 1
        self.key = self.key[mask]
        for name in self.fields:
            self.values[name] = self.values[name][mask]

    def state(self, prefix):
        """{prefix_key: keys, prefix_<field>: rows} for a checkpoint."""
        return {f"{prefix}_key": self.key,
                **{f"{prefix}_{name}": v for name, v in self.values.items()}}

    def restore(self, state, prefix, keep):
        """The rows of a ``state(prefix)`` whose keys ``keep(keys)`` selects (a mask); no
        history when the checkpoint has none under ``prefix``, or rows of another shape
        (line contact restarted with other ``gauss_points``: its history starts anew)."""
        if f"{prefix}_key" not in state:
            return
        key = np.asarray(state[f"{prefix}_key"], dtype=np.int64)
        if any(np.asarray(state[f"{prefix}_{name}"]).size != key.size * int(np.prod(shape))
               for name, (shape, _) in self.fields.items()):
            return
        mine = np.flatnonzero(keep(key))
        self.version += 1
        mine = mine[np.argsort(key[mine])]
        self.key = key[mine]
        for name, (shape, _) in self.fields.items():
            self.values[name] = np.asarray(state[f"{prefix}_{name}"]).reshape(key.size, *shape)[mine]
