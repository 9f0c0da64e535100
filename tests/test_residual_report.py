"""The residual report of a step that does not converge (fdpetsc/residual_report.py): arc
lengths against closed forms, node residuals against the assembled residual vector, and the
log line of a failing run, the same on one rank and on two."""
import math
import re

import numpy as np
import pytest

import fdpetsc  # noqa: F401

from tests.conftest import run_cli, write_scene
from tests.contact.test_contact_term import R, crossing_beams
from tests.hard.test_step_cuts import hopeless_scene


def test_arc_lengths_of_a_straight_beam_and_a_braid_wire(tmp_path):
    from fdpetsc.driver import prepare
    from fdpetsc.residual_report import node_arc_lengths

    scene = crossing_beams(2 * R + 0.6, n_a=6, n_b=4)
    (tmp_path / "beams").mkdir()
    _, model, _, _, _ = prepare(write_scene(tmp_path / "beams", scene))
    s = node_arc_lengths(model.layout, model.kinematics.l_e)
    lay = model.layout
    a = np.arange(lay.node_offset[0], lay.node_offset[1])  # beam a: 13 nodes over 2 mm
    assert s[a] == pytest.approx(np.arange(13) * 2.0 / 12, abs=1e-12)
    b = np.arange(lay.node_offset[1], lay.node_offset[2])
    assert s[b] == pytest.approx(np.arange(9) * 2.0 / 8, abs=1e-12)
    # A braid wire without interweave is a helix: length l / cos β (β from the axis).
    braid = {"braid": {"wires_per_family": 4, "radius": 2.0, "length": 5.0, "pitch_angle": 60.0,
                       "wire_radius": 0.05, "interweave": {"amplitude": 0.0, "every": 1},
                       "elements_per_wire": 40, "material": {"E": 1e5, "G": 4e4}},
             "output": {"dir": str(tmp_path / "o")}}
    (tmp_path / "braid").mkdir()
    from fdpetsc.model import build_model
    from fdpetsc.scene import load_scene

    # The model alone: without interweave the wires interpenetrate, which prepare() refuses.
    model = build_model(load_scene(write_scene(tmp_path / "braid", braid)), 1)
    s = node_arc_lengths(model.layout, model.kinematics.l_e)
    last = model.layout.node_offset[1:] - 1
    assert s[last] == pytest.approx(5.0 / math.cos(math.radians(60.0)), rel=1e-6)


def test_node_residuals_are_those_of_the_assembled_residual(tmp_path):
    """At a perturbed state with the wires in contact, the reported nodes and |R_node| are the
    largest node norms of the residual vector SNES sees (Dirichlet rows left out), and the
    Terms' shares add up to at least the total (triangle inequality)."""
    from fdpetsc.driver import prepare
    from fdpetsc.residual_report import largest_residuals, node_arc_lengths

    _, model, problem, _, _ = prepare(write_scene(tmp_path, crossing_beams(
        2 * R - 0.02, n_a=6, n_b=6, hold="ends", out=str(tmp_path / "out"))))
    asm = problem.assembler
    U = asm.U.duplicate()
    U.setArray(1e-3 * np.random.default_rng(0).standard_normal(U.getLocalSize()))
    asm.impose_dirichlet(U, 1.0)
    problem.begin_step(U, 1.0)
    asm.residual(U, asm.F, 1.0)  # the solver's last evaluation, which the report must drop
    report = largest_residuals(problem, U, 1.0, count=4)
    assert asm._cache is None  # the Terms hold the report's evaluation now: nothing reused
    lay = model.layout
    node_of_dof = np.repeat(np.arange(lay.n_nodes), np.diff(lay.dof_offset))

    def node_norms(terms):
        """|R_node| of the residual the Assembler assembles from ``terms`` alone."""
        every = asm.terms
        asm.terms = terms
        asm.invalidate()
        asm.raw_residual(U, asm.F, 1.0)
        asm.terms = every
        F = asm.F.getArray().copy()
        F[asm.bc_dofs - asm.lo] = 0.0
        return np.sqrt(np.bincount(node_of_dof, weights=F * F, minlength=lay.n_nodes))

    norms = node_norms(problem.terms)
    top = np.argsort(norms)[::-1][:4]
    s = node_arc_lengths(lay, model.kinematics.l_e)
    assert [r.norm for r in report] == pytest.approx(norms[top], rel=1e-12)
    assert [r.s for r in report] == pytest.approx(s[top], abs=1e-12)
    assert [r.wire for r in report] == [model.wire_names[lay.node_wire[i]] for i in top]
    # Each Term's share is the node norm of its own residual, assembled alone.
    for term in problem.terms:
        alone = node_norms([term])
        assert [r.terms[term.name] for r in report] == pytest.approx(alone[top], rel=1e-12, abs=1e-300)
    assert report[0].terms["beam-to-beam contact"] > 0.0


def test_a_failing_step_names_where_its_residual_sits_on_one_and_two_ranks(tmp_path):
    lines = []
    for ranks in (1, 2):
        out = tmp_path / f"o{ranks}"
        r = run_cli(["run", write_scene(tmp_path, hopeless_scene(str(out)))], ranks=ranks)
        assert r.returncode != 0
        found = re.findall(r"largest residuals of the last iterate: (.*)", r.stdout)
        assert found, r.stdout
        lines.append(found)
    assert lines[0] == lines[1]
    # "b at s = 0.3333 mm: 0.000297 (beam elasticity 0.0003); …": wire, position, size, Terms.
    assert re.fullmatch(r"(\w+ at s = [\d.]+ mm: [\d.e+-]+ \([^)]+\)(; )?)+", lines[0][0])
