"""Every file under cases/ is valid input, checked as `fdpetsc run` checks it before solving:
each scene through ``driver.prepare`` (scene keys, model, braid clearance, Terms), each sweep
and study file through its parser and the validation of all its variants. The full-resolution
cases are not run in CI, so this is what keeps them runnable when the scene format changes.
Nothing is solved and nothing is written."""
import os

import pytest

from fdpetsc import study, sweep
from fdpetsc import variants as V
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
    s = sweep.parse_sweep(os.path.join(ROOT, rel))
    points = V.make_variants(s.definition, sweep.grid(s.parameters, s.zip), "point")
    scenes = V.validate(points, "point", tmp_path)
    V.check_qois(points, scenes, s.qois or sweep.default_qois(scenes[0]), "point")
    assert len(points) > 1 and not os.listdir(tmp_path)


@pytest.mark.parametrize("rel", STUDIES)
def test_study_file_runs_pass_the_checks(rel, tmp_path):
    st = study.parse_study(os.path.join(ROOT, rel))
    _, runs = study.entries_and_runs(st)
    scenes = V.validate(runs, "run", tmp_path)
    V.check_qois(runs, scenes, [st.qoi], "run")
    assert len(runs) > 1 and not os.listdir(tmp_path)
