"""Every file under cases/ is valid input, checked as `fdpetsc run` checks it before solving:
each scene through ``driver.prepare`` (scene keys, model, braid clearance, Terms), each sweep
and study file through its parser and the validation of all its variants. The full-resolution
cases are not run in CI, so this is what keeps them runnable when the scene format changes.
Nothing is solved and nothing is written."""
import os

import pytest

from fdpetsc import study, sweep
from fdpetsc.driver import prepare

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _files(*folders):
    return sorted(os.path.join("cases", d, f) for d in folders
                  for f in os.listdir(os.path.join(ROOT, "cases", d)) if f.endswith(".yaml"))


SCENES = _files("tensile", "crimping", "stepwise", "examples")
SWEEPS = _files("sweeps")
STUDIES = _files("studies")


def test_every_case_folder_is_covered():
    folders = {d for d in os.listdir(os.path.join(ROOT, "cases"))
               if os.path.isdir(os.path.join(ROOT, "cases", d))}
    assert folders == {"tensile", "crimping", "stepwise", "examples", "sweeps", "studies"}


@pytest.mark.parametrize("rel", SCENES)
def test_scene_passes_the_checks_before_solving(rel, tmp_path):
    prepare(os.path.join(ROOT, rel), str(tmp_path / "out"))
    assert not os.listdir(tmp_path)


@pytest.mark.parametrize("rel", SWEEPS)
def test_sweep_file_variants_pass_the_checks(rel, tmp_path):
    points, _ = sweep.validated_points(sweep.parse_sweep(os.path.join(ROOT, rel)), tmp_path)
    assert len(points) > 1 and not os.listdir(tmp_path)


@pytest.mark.parametrize("rel", STUDIES)
def test_study_file_runs_pass_the_checks(rel, tmp_path):
    _, runs = study.validated_runs(study.parse_study(os.path.join(ROOT, rel)), tmp_path)
    assert len(runs) > 1 and not os.listdir(tmp_path)
