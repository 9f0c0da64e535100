"""``solver.path_rtol``: the steps before λ = 1 converge to a looser relative tolerance, the
last one to ``rtol``, so the result at λ = 1 is that of the tight run."""
import pytest

from tests.beam.test_mechanics import cantilever, tip_after_run
from tests.references.elastica import cantilever_tip_load


def test_loose_path_steps_and_a_tight_last_step(tmp_path):
    k = 5.0
    (tmp_path / "tight").mkdir()
    (tmp_path / "loose").mkdir()
    tight, _ = tip_after_run(tmp_path / "tight", cantilever(16, load=k, steps=4,
                                                            out=str(tmp_path / "tight/out")))
    loose, _ = tip_after_run(tmp_path / "loose", cantilever(16, load=k, steps=4,
                                                            out=str(tmp_path / "loose/out"),
                                                            path_rtol=1e-3))
    its_tight = [r["newton_iterations"] for r in tight[1:]]
    its_loose = [r["newton_iterations"] for r in loose[1:]]
    # fewer iterations on the way (each step still starts from the last one's state) ...
    assert sum(its_loose[:-1]) < sum(its_tight[:-1])
    assert all(a <= b for a, b in zip(its_loose[:-1], its_tight[:-1]))
    # ... and the same state at λ = 1, where the tight tolerance applies
    ref = cantilever_tip_load(k)
    for key in ("tip.x", "tip.y", "root.y"):
        assert loose[-1][key] == pytest.approx(tight[-1][key], rel=1e-7, abs=1e-12)
    assert abs(-loose[-1]["tip.y"] - ref.deflection) / ref.deflection < 1e-3
    assert loose[-1]["root.y"] == pytest.approx(k, rel=1e-8)
