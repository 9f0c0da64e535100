"""Writing post-processing files: CSV tables (10 significant digits, ``nan`` for an empty
value) and PNG figures (matplotlib, Agg, no display needed)."""
import contextlib
import csv
import os


def _cell(v):
    if isinstance(v, (int, str)) or (hasattr(v, "dtype") and v.dtype.kind in "iub"):
        return str(v)
    return f"{float(v):.10g}"


def write_csv(out_dir, name, columns):
    """``columns``: header → equally long sequences, written as rows in that order."""
    keys = list(columns)
    n = len(columns[keys[0]]) if keys else 0
    with open(os.path.join(out_dir, name), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for i in range(n):
            w.writerow([_cell(columns[k][i]) for k in keys])


@contextlib.contextmanager
def figure(out_dir, name, size=(7, 4.5)):
    """A matplotlib figure saved as ``name`` in out_dir when the block ends (axes grid on)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=size)
    try:
        yield fig
        for ax in fig.axes:
            ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, name), dpi=120)
    finally:
        plt.close(fig)
