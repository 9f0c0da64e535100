"""fdpetsc study: errors, Pareto front and recommendation on synthetic data; a tiny study end
to end against the elastica; the example study's reference against the exact rod solution."""
import csv
import json
import math
import os
import re

import numpy as np
import pytest
import yaml

from fdpetsc import study as S
from fdpetsc import variants as V
from tests.beam.test_mechanics import cantilever
from tests.conftest import ROOT, read_monitors, write_scene
from tests.references.bathe_bolourchi import reissner_tip_position
from tests.references.elastica import cantilever_tip_load

K = 3.0  # k = P L² / EI: a clearly nonlinear tip deflection (0.6 L)


def study_main(args):
    from fdpetsc.cli import main

    return main(["study"] + [str(a) for a in args])


def read_table(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# ---------------------------------------------------------------------- synthetic data


def test_errors_are_euclidean_and_relative_to_the_reference_norm():
    e, rel = S.errors([[3.0, 4.0], [0.0, 1.0]], [0.0, 0.0])
    assert e.tolist() == [5.0, 1.0]
    assert np.all(np.isnan(rel))  # a zero reference has no relative error
    e, rel = S.errors([[1.0, 2.0, 2.0], [1.0, 0.0, 0.0]], [1.0, 0.0, 0.0])
    assert e.tolist() == [math.sqrt(8.0), 0.0] and rel.tolist() == [math.sqrt(8.0), 0.0]
    e, rel = S.errors([[2.5], [1.5]], [-2.0])
    assert e.tolist() == [4.5, 3.5] and rel.tolist() == [2.25, 1.75]


def test_pareto_front_keeps_exactly_the_undominated_runs():
    cost = [1.0, 2.0, 3.0, 4.0, 2.0, np.nan, 5.0]
    error = [0.5, 0.1, 0.2, 0.01, 0.1, 1e-9, np.nan]
    # run 2 is beaten by run 1 (cheaper and better); run 4 ties run 1 in both (neither
    # dominates); runs 5, 6 have no cost or no error
    assert S.pareto_front(cost, error).tolist() == [True, True, False, True, True, False, False]
    # brute force on random data: a front run is beaten by nobody, every other run by someone
    rng = np.random.default_rng(3)
    c, e = rng.random(40), rng.random(40)
    front = S.pareto_front(c, e)
    for i in range(40):
        beaten = any(c[j] <= c[i] and e[j] <= e[i] and (c[j] < c[i] or e[j] < e[i])
                     for j in range(40))
        assert front[i] == (not beaten)


def test_recommendation_is_the_cheapest_run_within_tolerance():
    cost = [0.5, 1.0, 2.0, 4.0, 0.1]
    error = [0.3, 0.04, 0.01, 0.0, np.nan]
    assert S.cheapest_within(cost, error, 0.05) == 1
    assert S.cheapest_within(cost, error, 0.01) == 2   # the bound is inclusive
    assert S.cheapest_within(cost, error, 1e-3) == 3   # only the reference itself
    assert S.cheapest_within(cost[:3], error[:3], 1e-3) is None
    assert S.cheapest_within([np.nan, 3.0], [0.0, 0.0], 0.1) == 1  # no time: never cheapest


# ----------------------------------------------------------------------- end to end


def elastica_study(tmp_path, **study):
    write_scene(tmp_path, cantilever(4, load=K, steps=3), "base.yaml")
    spec = {"base": "base.yaml", "set": {"output.vtu": False},
            "quantity": {"name": "tip", "qoi": "final_monitor", "monitor": "tip"}, **study}
    return write_scene(tmp_path, spec, "study.yaml")


def test_element_study_against_the_elastica(tmp_path):
    ref = cantilever_tip_load(K)
    exact = [-float(ref.shortening), -float(ref.deflection), 0.0]  # tip displacement, L = 1
    path = elastica_study(tmp_path, ladders={"beams[0].elements": [1, 2, 4]},
                          reference=exact, tolerance={"relative": 2e-3})
    out = tmp_path / "st"
    assert study_main([path, "--out", out]) == 0
    rows = read_table(out / "study.csv")
    assert [(r["key"], r["value"], r["run"]) for r in rows] == [
        ("beams[0].elements", "1", "0000"), ("beams[0].elements", "2", "0001"),
        ("beams[0].elements", "4", "0002")]
    errors = []
    for r in rows:
        last = read_monitors(out / "runs" / r["run"] / "out")[-1]
        tip = np.array([last["tip.x"], last["tip.y"], last["tip.z"]])
        errors.append(np.linalg.norm(tip - exact))
        assert float(r["error"]) == pytest.approx(errors[-1], rel=1e-5)
        assert float(r["relative_error"]) == pytest.approx(errors[-1] / np.linalg.norm(exact),
                                                           rel=1e-5)
        assert r["within_tolerance"] == ("yes" if float(r["relative_error"]) <= 2e-3 else "no")
    assert errors[0] > errors[1] > errors[2]  # the discretization converges to the elastica
    assert errors[2] / np.linalg.norm(exact) < 2e-3 < errors[0] / np.linalg.norm(exact)
    within = [r for r in rows if r["within_tolerance"] == "yes"]
    cheapest = min(within, key=lambda r: float(r["wall_s"]))
    result = json.loads((out / "study.json").read_text())
    assert result["recommended"] == {"beams[0].elements": int(cheapest["value"])}
    assert result["reference"] == exact
    report = (out / "study.md").read_text()
    assert f"recommended beams[0].elements = {cheapest['value']}" in report
    with open(out / "study.png", "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_two_ladders_share_runs_and_compare_against_the_reference_run(tmp_path):
    # base: 4 elements, 3 steps; ladders end at the base values, so the reference run (every
    # ladder at its finest) is the base run, and it runs once
    path = elastica_study(tmp_path, ladders={"beams[0].elements": [2, 4], "solver.steps": [1, 3]},
                          tolerance={"absolute": 1e-6})
    out = tmp_path / "st"
    assert study_main([path, "--out", out]) == 0
    rows = read_table(out / "study.csv")
    assert [(r["key"], r["value"]) for r in rows] == [
        ("beams[0].elements", "2"), ("beams[0].elements", "4"), ("solver.steps", "1"),
        ("solver.steps", "3"), ("reference", "")]
    assert sorted(os.listdir(out / "runs")) == ["0000", "0001", "0002"]
    assert [r["run"] for r in rows] == ["0000", "0001", "0002", "0001", "0001"]
    assert float(rows[4]["error"]) == 0.0
    # the equilibrium does not depend on the load path: 1 step gives the same tip (to the
    # Newton tolerance), 2 elements do not
    assert float(rows[2]["error"]) < 1e-8 < 1e-4 < float(rows[0]["error"])
    result = json.loads((out / "study.json").read_text())
    assert result["recommended"]["beams[0].elements"] == 4
    assert result["recommended"]["solver.steps"] in (1, 3)


@pytest.mark.parametrize("change,pattern", [
    ({"tolerance": None}, r"tolerance: required key is missing"),
    ({"tolerance": {"relative": 1e-3, "absolute": 1.0}}, r"tolerance: give exactly one"),
    ({"reference": [1.0, 2.0]}, r"reference: needs 3 number\(s\), one per column of the "
                                r"quantity \(tip\.x, tip\.y, tip\.z\); got 2"),
    ({"ladders": {"beams[0].elements": [0, 4]}}, r"run 0000 \(beams\[0\]\.elements = 0\): "
                                                 r"beams\[0\]\.elements: must be >= 1"),
    ({"quantity": {"qoi": "surface_pressure"}}, r"surface_pressure: needs beam-to-surface"),
])
def test_bad_study_exits_2_and_writes_nothing(tmp_path, capsys, change, pattern):
    spec = {"ladders": {"beams[0].elements": [2, 4]}, "tolerance": {"relative": 1e-3}}
    spec.update(change)
    path = elastica_study(tmp_path, **{k: v for k, v in spec.items() if v is not None})
    assert study_main([path, "--out", tmp_path / "st"]) == 2
    err = capsys.readouterr().err
    assert re.search(pattern, err), err
    assert not (tmp_path / "st").exists()


def test_example_study_reference_is_the_exact_rod_solution_and_validates(tmp_path):
    path = os.path.join(ROOT, "cases", "studies", "bathe_bolourchi_elements.yaml")
    spec = yaml.safe_load(open(path))
    base = yaml.safe_load(open(os.path.join(os.path.dirname(path), spec["base"])))
    assert base["loads"] == [{"set": "tip", "force": [0, 0, 600]}]
    assert np.allclose(spec["reference"], reissner_tip_position(600.0, steps=3), atol=1e-6)
    study = S.parse_study(path)
    entries, runs = S.entries_and_runs(study)
    V.validate(runs, "run", str(tmp_path))
    assert [r.values for r in runs] == [{"beams[0].elements": n}
                                        for n in spec["ladders"]["beams[0].elements"]]


@pytest.mark.parametrize("name", sorted(n for n in os.listdir(os.path.join(ROOT, "cases", "studies"))
                                         if n.endswith(".yaml")))
def test_every_study_of_the_cases_parses_and_its_runs_validate(tmp_path, name):
    """What `fdpetsc study` checks before its first run, for every study file we ship."""
    study = S.parse_study(os.path.join(ROOT, "cases", "studies", name))
    entries, runs = S.entries_and_runs(study)
    assert len(runs) >= 2
    scenes = V.validate(runs, "run", str(tmp_path))
    V.check_qois(runs, scenes, [study.qoi], "run")
