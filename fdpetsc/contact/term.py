"""The beam-to-beam contact Term: penalty point contact at wire crossings, across ranks.

Potential Π_c = Σ_pairs ½ ε_p(λ) ⟨ḡ⟩², ḡ = sign(n · n_prev) d_bb − R1 − R2 (``pairs``).
With ``line_contact`` each pair also integrates the penalty along its first element
(``line``), and its point contact is weighted by w_p(α) = 1 − w_l(α), α the angle between
the wires at the closest point (line contact where they lie along each other).

Search and ownership:
- the centerlines of the elements are allgathered and every rank boxes all of them
  (Hermite control polygon, inflated by the radius and ``search_margin``), so every rank
  finds the same candidate pairs (e1 < e2); the rank owning e1 evaluates the pair, reading
  e2's centerline DOFs as ghosts when e2 lies on another rank, and adds the coupling blocks
  to the global Mat;
- the broad phase runs once per load step, at its start. Safety rule: after the step has
  converged the search is repeated at the converged state with the margin g_act/2; a pair
  found then within force range (gap bound ≤ g_act) that was not a candidate means the step
  missed a contact, so the new pairs join the candidates and the step is solved again from
  its start (``verify_step``);
- the Jacobian pattern holds only the candidates near contact: a lower bound of the pair's
  gap (``search.centerline_distance_bounds``) within ``pattern_reach`` = 2 m + g_act (m the
  search margin, g_act the gap where the law's force starts), the pairs that can come into
  contact under the search's own displacement rule. A candidate that becomes active outside
  the pattern in a Newton iteration joins it at once (``changed``), and the Assembler
  re-preallocates the Jacobian in place before inserting its tangent, so no pair is dropped,
  the Newton step is exact and there are no mallocs. At a step's start the pattern is
  re-created from the near pairs only when it must grow, which also drops stale pairs;
- a Newton iterate evaluates the candidates (in the pattern or not) whose elements moved
  far enough since the search to reach the force range: every point of an
  element moved at most δ_e, the largest displacement of its Bézier control points
  (``search.element_displacements``), so a pair with δ1 + δ2 < ḡ_lb − g_act (ḡ_lb its gap
  bound at the search) has no force and is skipped, exactly. At the converged state of a
  step every candidate is evaluated (``accept_step``): histories, figures and output cover
  them all.

History normal: n_prev of a pair is the ``normal_next`` of its last converged evaluation,
taken when the pair first becomes a candidate (at a converged state) and after every
converged step; Newton iterations and rejected steps never change it. Pairs live with the
rank owning e1, which never changes (wires do not migrate), so n_prev needs no exchange.
The projections of a Newton iterate start from the pairs' points of the step's last
evaluation (``_evaluate``), those of a step's first from the history's.
"""
import numpy as np

from fdpetsc.assembly import Blocks
from fdpetsc.beam import _hermite
from fdpetsc.beam._hermite import CENTERLINE_DOFS
from fdpetsc.contact import pairs as contact_pairs
from fdpetsc.contact import search
from fdpetsc.contact.history import PairHistory
from fdpetsc.contact.line import LineRule, evaluate_line_pairs
from fdpetsc.penalty_laws import activation_gap
from fdpetsc.reductions import global_min

_CONVERGED = (contact_pairs.STATUS_ACTIVE, contact_pairs.STATUS_INACTIVE)


def _weighted_points(res, wp):
    """Rows holding a point contact that carries weight (w_p > 0)."""
    return np.isin(res.status, _CONVERGED) & (wp > 0.0)


def _keeps_history(res):
    """Pairs whose normal becomes their history normal: the converged ones, and degenerate
    ones with a normal (too close to parallel for point contact, but a crossing is still
    seen against it; d_bb = 0 has none)."""
    return np.isin(res.status, _CONVERGED) | (
        (res.status == contact_pairs.STATUS_DEGENERATE) & np.any(res.normal != 0.0, axis=1))


class BeamToBeamContact:
    name = "beam-to-beam contact"
    timer = "contact_evaluation"
    symmetric_tangent = True  # Hessian of ½ ε g² at the closest points (ξ, η stationary)

    def __init__(self, model, rank, settings, comm, timers):
        lay = model.layout
        kin = model.kinematics
        self.s = settings
        self.timers = timers
        self.mpi = comm.tompi4py()
        self.n_el = lay.n_elements
        self.wire = lay.elem_wire
        self.radius = model.wire_radius[lay.elem_wire]
        self.family = (model.wire_family[lay.elem_wire]
                       if settings.candidates == "opposite_families" else None)
        self.closed = search.last_in_wire(lay.elem_wire)
        self.first = np.roll(self.closed, 1)  # the element after a wire's last is a first
        self.l_e = kin.l_e
        self.owned = model.owned_elements(rank)
        self.cl_dofs = lay.elem_dofs[:, CENTERLINE_DOFS]
        self.xt_ref = kin.reference_centerline(np.arange(lay.n_elements))
        self.pairs = np.zeros((0, 2), dtype=np.int64)  # candidates of this step (owned), by key
        self._start = np.zeros((0, 2))  # each candidate's projection start (``_evaluate``)
        self._slack = np.zeros(0)  # ḡ_lb − g_act of each candidate at the search (−∞: unknown)
        self._xt_search = None  # centerlines of all elements at the search
        self._evaluated = self.pairs  # the pairs of the last evaluation (``_evaluation``)
        self._lam = 0.0  # λ of the last evaluation
        self.pattern_pairs = np.zeros((0, 2), dtype=np.int64)
        self.changed = False
        # g_act: the gap below which the law has force; pattern_reach: see the module docstring.
        self.g_act = activation_gap(settings.law, settings.regularization)
        self.pattern_reach = 2.0 * settings.search_margin + self.g_act
        self._ghosted = np.zeros(0, dtype=np.int64)  # elements whose DOFs ghost_dofs() gave
        self.history = PairHistory({"n": ((3,), 0.0), "xi": ((2,), np.nan)})
        lc = settings.line_contact
        self.line = None if lc is None else LineRule.of(lc.gauss_points, lc.shift_angles,
                                                        lc.penalty_factor)
        n_gp = 0 if lc is None else lc.gauss_points
        # per Gauss point of line contact: history normal, whether it has one, last η
        self.line_history = PairHistory({"n": ((n_gp, 3), 0.0), "has": ((n_gp,), False),
                                         "eta": ((n_gp,), np.nan)})
        self._line_start = np.zeros((0, n_gp))  # each candidate's η warm starts
        # A restarted run stores its point histories again at its first converged state,
        # before the first step (``init_history``), with the rules of ``_store_point_history``.
        self._restored = False
        self._evaluation = None  # ``pairs.ElementPairs`` of the last evaluation
        self._line = None  # ``line.LineResult`` of the last evaluation (with line contact)
        self._wp = np.zeros(0)  # point-contact weight w_p of each row of the last evaluation
        self.stats = {"candidate_pairs": 0, "active_pairs": 0, "degenerate_pairs": 0,
                      "not_converged_pairs": 0, "min_gap": None, "searches": 0, "re_solves": 0,
                      "trial_reuses": 0, "crossed_apart": 0,
                      "pattern_pairs": 0, "pattern_growths": 0, "active_pairs_per_step": [],
                      "degenerate_penetrating": 0, "degenerate_penetrating_steps": 0,
                      "line_active_points": 0,
                      "line_contact_since_step": None if lc is None else 0}
        self._growths = 0  # in-step pattern growths on this rank since the last step
        # (inputs, results) of the last trial state's evaluation (``gaps_at``), for the next
        # iterate's (``_contact_at``)
        self._trial = None

    @property
    def _last(self):
        """The PairResult of the last evaluation (of ``_evaluated``)."""
        return self._evaluation.result

    def last_evaluation(self):
        """(the element pairs, their ``pairs.ElementPairs``, the point weights w_p, the
        ``line.LineResult`` or None) of the last evaluation, None before the first
        (``fdpetsc.diagnose``)."""
        if self._evaluation is None:
            return None
        return self._evaluated, self._evaluation, self._wp, self._line

    # search --------------------------------------------------------------------------------
    def _xt(self, view, elements):
        return self.xt_ref[elements] + view.values(self.cl_dofs[elements])

    def _search(self, view, margin):
        """Owned candidate pairs (e1 owned, e1 < e2) from the boxes of all elements, a lower
        bound of each one's gap, d_lb − R1 − R2, and the centerlines of all elements. The
        owners' centerlines are allgathered, so every rank finds the same pairs."""
        with self.timers.section("contact_search"):
            xt = np.concatenate(self.mpi.allgather(self._xt(view, self.owned)))
            lo, hi = search.element_boxes(xt, self.l_e, self.radius, margin)
            found = search.candidate_pairs_from_boxes(lo, hi, self.wire, self.family,
                                                      self.s.exclude_neighbours)
            found = found[np.isin(found[:, 0], self.owned)]
            gap = (search.centerline_distance_bounds(xt, self.l_e, found)
                   - self.radius[found[:, 0]] - self.radius[found[:, 1]])
            self.stats["searches"] += 1
        return found, gap, xt

    def _set_candidates(self, pairs, slack):
        """The candidates (sorted by key) and their slacks ḡ_lb − g_act; their projections
        start from their history (the last converged step's points)."""
        order = np.argsort(self._key(pairs))
        self.pairs, self._slack = pairs[order], slack[order]
        self._start = self._history(self.pairs)[2]
        self._line_start = self.line_history.lookup(self._key(self.pairs))[1]["eta"]

    def _key(self, p):
        return p[:, 0] * self.n_el + p[:, 1]

    def _rows(self, p):
        """Rows of the candidates p among the candidates (sorted by key)."""
        return np.searchsorted(self._key(self.pairs), self._key(p))

    def _pair_dofs(self, p):
        """(k, 24) centerline DOFs of the element pairs p."""
        return np.concatenate([self.cl_dofs[p[:, 0]], self.cl_dofs[p[:, 1]]], axis=1)

    def _extend_pattern(self, new):
        """Add the pairs ``new`` to the pattern; True if any was not in it."""
        fresh = new[~np.isin(self._key(new), self._key(self.pattern_pairs))]
        if fresh.size:
            self.pattern_pairs = np.unique(np.concatenate([self.pattern_pairs, fresh]), axis=0)
            self.changed = True
        return bool(fresh.size)

    def _need_ghosts(self):
        """Mark the pattern changed when a candidate's e2 on another rank is no ghost yet."""
        e2 = self.pairs[:, 1]
        if not np.isin(e2[~np.isin(e2, self.owned)], self._ghosted).all():
            self.changed = True

    def init_history(self, view):
        """History of candidates that have none, from the current converged state (called
        once the ghosts of new pairs are imported); after a restart, every point history again
        (``_store_point_history``: a checkpoint of an older version may lack its rules)."""
        if self._restored:
            self._store_point_history(
                self.pairs, self._evaluate(view, self.pairs, 0.0, self.s.history_normal),
                None if self.line is None else
                self._evaluate_line(view, self.pairs, 0.0, self.s.history_normal))
        self._restored = False
        keys = self._key(self.pairs)
        need = self.pairs[~np.isin(keys, self.history.key)]
        if need.size:
            out = self._evaluate(view, need, 0.0, use_history=False)
            ok = _keeps_history(out.result)
            self.history.store(self._key(need[ok]), n=out.result.normal_next[ok],
                               xi=out.own[ok])
        if self.line is not None:
            need = self.pairs[~np.isin(keys, self.line_history.key)]
            if need.size:
                self._store_line_history(need, self._evaluate_line(view, need, 0.0, False))

    def _store_point_history(self, p, out, line):
        """The point contacts' normals of the converged evaluation ``out`` of the pairs p
        become their history (``_keeps_history``), those of ``_line_side`` turned to their
        line contact's side (``line``: its evaluation, None without line contact; before
        its own history is stored, which ``_line_side`` judges against).

        A pair whose point lies just outside its elements, held by the neighbouring pair
        across the node (``pairs.outside_holders``), takes the holder's history normal at
        its own (ξ, η): it owns the point once the point moves across the node, and the
        normal it kept from the last step it owned it may be stale. The full PED at
        λ = 0.2598: the point of two wires sliding along each other lay at η = 1.001 of
        one pair, ḡ = +2.7 µm held by the next; the pair's own history normal, from steps
        before, gave ḡ = −62.7 µm there, so every Newton step that moved the point across
        the node was cut to 1/8 by the gap limit and no increment converged.

        A pair whose point lies outside its elements and that no neighbour hands one loses
        its history: it holds no contact, and the normal it kept would be stale when the
        point comes back (the full PED at λ = 0.754: pair (2752, 8730) had not held the
        point since before step 340, got it back at step 366 with ḡ = −65.8 µm at
        d = 35.8 µm, and from λ = 0.789 the Newton steps failed against its force). A point
        contact judged crossed with its wires apart (d > R1 + R2) takes its present normal
        (their count is returned, a warning on the step): it is such a stale normal, or
        wires that passed wholly through each other within a step, which nothing can push
        back."""
        res = out.result
        kept = _keeps_history(res)
        normal = res.normal_next.copy()
        # Crossed with the wires apart: as for the Gauss points, only touching wires can have
        # passed through each other; at a converged state such a normal is a stale one
        # (below), and kept it would pull the wires together.
        apart = kept & (res.sign < 0.0) & ~self._touching(p, res.gap)
        turn = apart | (False if line is None else self._line_side(p, res, line))
        normal[turn] = -normal[turn]
        rows, holders = contact_pairs.outside_holders(out, self.l_e, self.radius, self.wire)
        normal[rows] = normal[holders]
        kept[rows] = True
        lost = (res.status == contact_pairs.STATUS_OUTSIDE) & ~kept
        self.history.store(self._key(p[kept]), n=normal[kept], xi=out.own[kept])
        self.history.discard(self._key(p[lost]))
        return int(apart.sum())

    def _line_side(self, p, res, line):
        """Rows of the pairs p whose point contact is crossed (s = −1: the wires on the other
        side of its history normal, ḡ = −d − R1 − R2) while the line contact of the same
        element pair has weighted Gauss points judged against a history of their own and none
        of them is crossed. Where wires lie along each other the closest point slides far for
        a small motion, and the normal a point contact kept from another point of the valley
        may say the wires passed through each other when they did not (the full PED at
        λ = 0.2568: ḡ = −62 µm at the point, +2.3 µm at the Gauss points of the same pair,
        and every increment failed). The Gauss points' side is the wires' side: those rows'
        point contacts take their present normal +n as history normal."""
        _, hist = self.line_history.lookup(self._key(p))
        judged = line.weighted & hist["has"]
        crossed = judged & (line.gap <= -self._touching_distance(p)[:, None])
        return (_keeps_history(res) & (res.sign < 0.0) & judged.any(axis=1)
                & ~crossed.any(axis=1))

    def _touching_distance(self, p):
        """R1 + R2 of the pairs p."""
        return self.radius[p[:, 0]] + self.radius[p[:, 1]]

    def _touching(self, p, gap):
        """Where the wires of the pairs p touch, d = |ḡ + R1 + R2| ≤ R1 + R2 (crossed or
        not), from their gaps ḡ: per pair (m,) or per Gauss point (m, n)."""
        reach = self._touching_distance(p).reshape(-1, *(1,) * (gap.ndim - 1))
        return np.abs(gap + reach) <= reach

    def _store_line_history(self, p, line):
        """Each held Gauss point's normal and η become its history where d ≤ R1 + R2 (a
        crossing is judged only there, ``_line_kernels``); the others lose theirs (kept, a
        normal from an earlier visit would judge a point that came back later)."""
        has = line.held & self._touching(p, line.gap)
        self.line_history.store(self._key(p), n=line.normal_next, has=has,
                                eta=np.where(has, line.eta, np.nan))

    def begin_step(self, view, lam):
        pairs, gap, self._xt_search = self._search(view, self.s.search_margin)
        near = pairs[gap <= self.pattern_reach]
        self._set_candidates(pairs, gap - self.g_act)
        # A pair back among the candidates starts from its present normal (``init_history``),
        # not from the one it left with: the full PED at λ = 0.478 found pair
        # (5756, 8147) again after steps away, with a normal it had kept from then turned
        # over, ḡ = −0.119 mm at d = 88 µm, and its penalty pulled the wires together with
        # up to 487 N over the next 30 steps.
        keys = self._key(self.pairs)
        self.history.retain(keys)
        self.line_history.retain(keys)
        if not np.isin(self._key(near), self._key(self.pattern_pairs)).all():
            self.pattern_pairs = near  # re-created anyway: leave out pairs no longer near
            self.changed = True
        self._need_ghosts()

    def verify_step(self, view):
        """False when the converged state has pairs within force range (gap bound ≤ g_act)
        that were no candidates (they join the candidates; the caller solves the step again).
        Boxes inflated by g_act/2 miss no pair with ḡ ≤ g_act."""
        now, gap, _ = self._search(view, 0.5 * self.g_act)
        now = now[gap <= self.g_act]
        missed = now[~np.isin(self._key(now), self._key(self.pairs))]
        n_missed = self.mpi.allreduce(int(missed.shape[0]))
        if n_missed == 0:
            return True
        self.stats["re_solves"] += 1
        self._set_candidates(np.concatenate([self.pairs, missed]),
                             np.concatenate([self._slack, np.full(missed.shape[0], -np.inf)]))
        self._extend_pattern(missed)
        self._need_ghosts()
        return False

    # evaluation ------------------------------------------------------------------------------
    def _history(self, p):
        """(has, n_prev, (ξ, η) start) of the pairs p: whether each has a history, its
        history normal (0 if none) and its last converged closest point (NaN if none)."""
        has, rows = self.history.lookup(self._key(p))
        return has, rows["n"], rows["xi"]

    def _evaluate(self, view, p, lam, use_history):
        """``ElementPairs`` of the candidates p (``pairs.evaluate_element_pairs``).

        Each projection starts from the pair's own point of its last evaluation in this
        step (the step's first from the last converged step's): a braid released from its
        drag moves its crossings by up to 0.8 of an element within one step (the full PED
        at λ = 0.148), and a start that far off converged to a stationary point outside
        the element while the crossing inside went unseen for an iteration."""
        has, n_prev, point = self._history(p)
        rows = self._rows(p)
        law, params = self._law(lam)
        out = contact_pairs.evaluate_element_pairs(
            p, lambda elements: self._xt(view, elements), self.l_e, self.radius, self.first,
            self.closed, self.wire, n_prev=n_prev, has_prev=has, history_point=point,
            start=self._start[rows],
            use_history=use_history, law=law, params=params,
            min_angle=np.radians(self.s.min_angle))
        self._start[rows] = out.own
        return out

    def _law(self, lam):
        eps = self.s.penalty.at(lam)
        return ((contact_pairs.LAW_LINEAR, [eps]) if self.s.law == "linear" else
                (contact_pairs.LAW_LINEAR_QUADRATIC, [eps, self.s.regularization]))

    def _evaluate_line(self, view, p, lam, use_history):
        """``line.LineResult`` of the candidates p, each Gauss point's projection starting
        from its last η (as ``_evaluate``), with its own history normal."""
        _, hist = self.line_history.lookup(self._key(p))
        rows = self._rows(p)
        law, params = self._law(lam)
        e1, e2 = p[:, 0], p[:, 1]
        out = evaluate_line_pairs(
            self._xt(view, e1), self.l_e[e1], self._xt(view, e2), self.l_e[e2],
            self.radius[e1], self.radius[e2], self.line, law=law, params=params,
            n_prev=hist["n"], has_prev=hist["has"], history_eta=hist["eta"],
            use_history=use_history,
            eta0=self._line_start[rows], closed2=self.closed[e2])
        self._line_start[rows] = np.where(out.held, out.eta, self._line_start[rows])
        return out

    def _point_weights(self, view, out):
        """w_p of each row of the ``ElementPairs`` out at its closest point (1 without line
        contact, and where the row holds no point)."""
        res = out.result
        w = np.ones(res.status.size)
        if self.line is None:
            return w
        ok = np.flatnonzero(np.isin(res.status, _CONVERGED))
        g1, g2 = out.geometry[ok, 0], out.geometry[ok, 1]
        t1 = _hermite.unit_tangents(self._xt(view, g1), self.l_e[g1], res.xi[ok])
        t2 = _hermite.unit_tangents(self._xt(view, g2), self.l_e[g2], res.eta[ok])
        w[ok] = self.line.point_weight(np.einsum("ij,ij->i", t1, t2))
        return w

    def _blocks(self, p, residual, tangent, want_K):
        return Blocks(self._pair_dofs(p), residual, tangent if want_K else None)

    def _within_reach(self, view, dview=None, limit=0.0):
        """The candidates that may have force at this state: those whose elements moved
        since the search by δ1 + δ2 ≥ their slack ḡ_lb − g_act (every point of an element
        moved by at most its δ, so the others' gaps are still > g_act). With an increment
        ``dview``, those that it may also bring within ``limit`` of the force range: its own
        control-point bounds added, the slack less ``limit``."""
        far = np.flatnonzero(self._slack > limit)
        if not far.size:
            return self.pairs
        p = self.pairs[far]
        elements, index = np.unique(p, return_inverse=True)
        l_e = self.l_e[elements]
        delta = search.element_displacements(self._xt(view, elements),
                                             self._xt_search[elements], l_e)
        if dview is not None:
            step = dview.values(self.cl_dofs[elements])
            delta += search.element_displacements(step, np.zeros_like(step), l_e)
        moved = delta[index].reshape(p.shape).sum(axis=1) >= self._slack[far] - limit
        keep = np.ones(self.pairs.shape[0], dtype=bool)
        keep[far[~moved]] = False
        return self.pairs[keep]

    def _inputs(self, view, p, lam):
        """What an evaluation of the pairs p at ``view`` reads besides the constant settings:
        λ, the state, the pairs, their warm starts and the histories."""
        rows = self._rows(p)
        return (lam, view.owned, view.ghost_values, self._key(p), self._start[rows],
                self._line_start[rows], self.history.version, self.line_history.version)

    def _serves(self, trial, view, p, lam):
        """Whether the kept ``trial`` (its inputs, pairs, …) holds the pairs p and was
        evaluated from what its pairs would read now (bitwise; NaN, no warm start, equals
        NaN)."""
        inputs, pairs = trial[:2]
        return (np.isin(self._key(p), self._key(pairs)).all()
                and all(np.array_equal(a, b, equal_nan=True)
                        for a, b in zip(inputs, self._inputs(view, pairs, lam))))

    def _contact_at(self, view, p, lam, keep=False):
        """(pairs, point ``ElementPairs``, ``LineResult`` or None) of the pairs p at ``view``,
        the warm starts advanced. With the basic line search the trial state of a Newton
        step's limits (``gaps_at``, ``keep``) is the next iterate: that evaluation, one of
        two per iteration, is kept and serves the next one from the same inputs
        (``_inputs``, bitwise) if its pairs include p. Its pairs are then the ones
        evaluated: the others can have no force (``_within_reach``)."""
        trial, self._trial = self._trial, None
        if trial is not None and self._serves(trial, view, p, lam):
            p, out, line, start, line_start = trial[1:]
            rows = self._rows(p)
            self._start[rows], self._line_start[rows] = start, line_start
            self.stats["trial_reuses"] += 1
        else:
            inputs = self._inputs(view, p, lam) if keep else None
            out = self._evaluate(view, p, lam, self.s.history_normal)
            line = (None if self.line is None else
                    self._evaluate_line(view, p, lam, self.s.history_normal))
            if keep:
                rows = self._rows(p)
                trial = (inputs, p, out, line, self._start[rows], self._line_start[rows])
        if keep:
            self._trial = trial
        return p, out, line

    def evaluate(self, view, lam, want_K, every_candidate=False):
        """Blocks of the active pairs among the candidates within reach (among all
        candidates with ``every_candidate``)."""
        pairs = self.pairs if every_candidate else self._within_reach(view)
        pairs, out, line = self._contact_at(view, pairs, lam)
        res = out.result
        self._evaluation, self._evaluated, self._lam = out, pairs, lam
        self._wp = self._point_weights(view, out)
        w = self._wp[res.active]
        on = w > 0.0
        act = out.geometry[res.active[on]]
        # Active outside the pattern: it grows now, the Assembler re-preallocates before K goes in.
        self._growths += self._extend_pattern(act)
        if self.line is None:
            return [self._blocks(act, res.residual, res.tangent, want_K)]
        w = w[on]
        blocks = [self._blocks(act, w[:, None] * res.residual[on],
                               w[:, None, None] * res.tangent[on], want_K)]
        self._line = line
        act = pairs[self._line.active]
        self._growths += self._extend_pattern(act)
        return blocks + [self._blocks(act, self._line.residual, self._line.tangent, want_K)]

    def gap_increments(self, view, dview, limit):
        """(ḡ, Δḡ) of the pairs with a converged projection at the state ``view`` (the last
        one evaluated), Δḡ = n · (Δr1(ξ) − Δr2(η)) the linearized change by the increment
        ``dview`` at their closest points: the point-contact points that carry weight
        (w_p > 0) and, with line contact, the held Gauss points with w_l > 0. The
        candidates the iterate skipped that the increment may bring within ``limit`` of
        the force range are evaluated here."""
        if self._evaluation is None:
            return np.zeros(0), np.zeros(0)
        pairs = self._within_reach(view, dview, limit)
        # A superset of the rows the iterate evaluated at this state: only the others are new.
        extra = pairs[~np.isin(self._key(pairs), self._key(self._evaluated))]
        parts = [(self._evaluated, self._evaluation, self._wp, self._line)]
        if extra.size:
            out = self._evaluate(view, extra, self._lam, self.s.history_normal)
            line = (None if self.line is None else
                    self._evaluate_line(view, extra, self._lam, self.s.history_normal))
            parts.append((extra, out, self._point_weights(view, out), line))
        gap, dgap = [], []
        for rows, out, wp, line in parts:
            res = out.result
            ok = _weighted_points(res, wp)
            gap.append(res.gap[ok])
            dgap.append(self._gap_change(dview, out.geometry[ok], res.xi[ok], res.eta[ok],
                                         res.normal_next[ok]))
            if line is not None:
                i, j = np.nonzero(line.weighted)
                gap.append(line.gap[i, j])
                dgap.append(self._gap_change(dview, rows[i], self.line.xi[j], line.eta[i, j],
                                             line.normal_next[i, j]))
        return np.concatenate(gap), np.concatenate(dgap)

    def _gap_change(self, dview, p, xi, eta, normal):
        """n · (Δr1(ξ) − Δr2(η)) of points (ξ, η) on the element pairs p by ``dview``."""
        e1, e2 = p[:, 0], p[:, 1]
        d1 = _hermite.points(dview.values(self.cl_dofs[e1]), self.l_e[e1], xi)
        d2 = _hermite.points(dview.values(self.cl_dofs[e2]), self.l_e[e2], eta)
        return np.einsum("ij,ij->i", normal, d1 - d2)

    def gaps_at(self, view):
        """(element pairs, ḡ at the last evaluated state, ḡ at the state ``view``) of the
        contact points of the last evaluation's rows at ``view`` (``pairs.earlier_gaps``;
        +inf: no point). The warm starts stay those of the last evaluation: ``view`` is a
        trial state, not the next iterate. A point counts where it carries point contact
        at ``view`` (w_p > 0); with line contact the Gauss points follow
        (``_line_gaps``). The trial is evaluated for the pairs within reach there too, and
        kept for the next iterate (``_contact_at``)."""
        if self._evaluation is None:
            return np.zeros((0, 2), dtype=np.int64), np.zeros(0), np.zeros(0)
        start, line_start = self._start.copy(), self._line_start.copy()
        pairs = np.unique(np.concatenate([self._evaluated, self._within_reach(view)]), axis=0)
        rows = np.searchsorted(self._key(pairs), self._key(self._evaluated))  # sorted by key
        _, full, line = self._contact_at(view, pairs, self._lam, keep=True)
        trial = contact_pairs.ElementPairs(contact_pairs.take_rows(full.result, rows),
                                           full.geometry[rows], full.own[rows])
        before, after = contact_pairs.earlier_gaps(self._evaluation, trial, self.l_e,
                                                   self.radius, self.wire)
        after = np.where(self._point_weights(view, trial) > 0.0, after, np.inf)
        out = (self._evaluated, before, after)
        if self.line is not None:
            out = tuple(np.concatenate([a, b]) for a, b in
                        zip(out, self._line_gaps(contact_pairs.take_rows(line, rows))))
        self._start, self._line_start = start, line_start
        return out

    def _line_gaps(self, trial):
        """(element pairs, ḡ at the last evaluation, ḡ at the trial) of every Gauss point of
        the last evaluation's rows: after, +inf where the point is not held or has no
        weight at the trial; before, its gap then on any element of the same other wire
        (a point sliding past a node changes rows), +inf where it was held on none."""
        pairs, last = self._evaluated, self._line
        n = self.line.xi.size
        key = ((pairs[:, 0, None] * n + np.arange(n)) * (int(self.wire.max()) + 1)
               + self.wire[pairs[:, 1], None]).ravel()
        unique, index = np.unique(key, return_inverse=True)
        before = np.full(unique.size, np.inf)
        np.minimum.at(before, index, np.where(last.held, last.gap, np.inf).ravel())
        after = np.where(trial.weighted, trial.gap, np.inf).ravel()
        return np.repeat(pairs, n, axis=0), before[index], after

    def accept_step(self, view):
        """Histories and figures of the converged state, from every candidate."""
        if self._evaluated.shape[0] < self.pairs.shape[0]:
            self.evaluate(view, self._lam, False, every_candidate=True)
        res = self._last
        penetrating, _ = self._degenerate_penetration(res)  # against the previous history
        apart = self._store_point_history(self._evaluated, self._evaluation, self._line)
        line_active = 0
        gaps = [res.gap[_weighted_points(res, self._wp)]]
        if self.line is not None:
            self._store_line_history(self._evaluated, self._line)
            line_active = int(np.sum(self._line.status == contact_pairs.STATUS_ACTIVE))
            gaps.append(self._line.gap[self._line.weighted])
        counts = np.array([self.pairs.shape[0], int(np.sum(self._wp[res.active] > 0.0)),
                           int(np.sum(res.status == contact_pairs.STATUS_DEGENERATE)),
                           int(np.sum(res.status == contact_pairs.STATUS_NOT_CONVERGED)),
                           self.pattern_pairs.shape[0], self._growths, int(penetrating.sum()),
                           line_active, apart])
        counts = self.mpi.allreduce(counts)
        self._growths = 0
        self.stats["pattern_pairs"] = int(counts[4])
        self.stats["pattern_growths"] += int(counts[5])
        self.stats["line_active_points"] = int(counts[7])
        self.stats["crossed_apart"] = int(counts[8])
        gaps = np.concatenate(gaps)
        g = global_min(self.mpi, float(gaps.min()) if gaps.size else np.inf)
        self.stats.update(candidate_pairs=int(counts[0]), active_pairs=int(counts[1]),
                          degenerate_pairs=int(counts[2]), not_converged_pairs=int(counts[3]),
                          min_gap=None if not np.isfinite(g) else g)
        self.stats["active_pairs_per_step"].append(int(counts[1]))
        self.stats["degenerate_penetrating"] = int(counts[6])
        self.stats["degenerate_penetrating_steps"] = (
            self.stats["degenerate_penetrating_steps"] + int(counts[6] > 0))

    # degenerate pairs ----------------------------------------------------------------------------
    def _degenerate_penetration(self, res):
        """Masks (penetrating, crossed) of the degenerate pairs of the last evaluation
        (of ``_evaluated``), which carry no force: crossed, their normal n on the other side of
        their history normal (n · n_prev < 0, the centerlines passed through each other);
        penetrating, crossed or closer than R1 + R2 (ḡ < 0, also d_bb = 0). With line
        contact an overlap is no penetration: the line carries it (only crossings count),
        and the Gauss points judge the crossing where they can (``_line_side``: a pair
        whose Gauss points with a history are all uncrossed is not crossed), and like theirs
        a crossing is judged only where the wires touch (d ≤ R1 + R2). The normal of
        wires closer to parallel than min_angle turns with every slide along each other:
        the full PED (λ = 0.337–0.35) had such a pair "crossed" against its history while
        its Gauss points, 2 µm apart, were not, and (λ = 0.53–0.55) pairs whose wires lay
        apart, their Gauss points without history."""
        degenerate = res.status == contact_pairs.STATUS_DEGENERATE
        has, n_prev, point = self._history(self._evaluated)
        own = self._evaluation.own
        with np.errstate(invalid="ignore"):  # NaN: no history point, the normal applies
            far = (np.abs(own - point) > contact_pairs.HISTORY_REACH).any(axis=1)
        crossed = degenerate & has & ~far & (np.einsum("ij,ij->i", res.normal, n_prev) < 0.0)
        if self.line is not None:
            p = self._evaluated
            crossed &= self._touching(p, res.gap) & ~self._line_side(p, res, self._line)
            return crossed, crossed
        return degenerate & ((res.gap < 0.0) | crossed), crossed

    def inadmissible(self):
        """Why the last evaluated state (a converged one) is no valid state, '' if it is:
        degenerate pairs whose centerlines crossed (collective). Nothing can push them back
        (no force while degenerate, and the history normal then holds them on the wrong
        side), so the load-step controller rejects the state like an unconverged one."""
        _, crossed = self._degenerate_penetration(self._last)
        n = self.mpi.allreduce(int(crossed.sum()))
        if not n:
            return ""
        return (f"{n} degenerate contact pairs crossed: tangents closer to parallel than "
                f"min_angle = {self.s.min_angle:g}°, no contact force")

    def step_warnings(self):
        """Warnings on the converged step for the log (rank 0 prints them)."""
        warnings = []
        apart = self.stats["crossed_apart"]
        if apart:
            warnings.append(f"{apart} point contacts judged crossed with their wires apart "
                            "(d > R1 + R2, a stale history normal or wires passed wholly "
                            "through each other) take their present normal as history normal")
        n = self.stats["degenerate_penetrating"]
        if not n:
            return warnings
        angle = f"tangents closer to parallel than min_angle = {self.s.min_angle:g}°"
        if self.line is not None:
            return warnings + [
                f"{n} degenerate contact pairs crossed (normal opposite to the history "
                f"normal, {angle}, the wires touching, and the Gauss points of their line "
                "contact crossed or without history)"]
        return warnings + [f"{n} degenerate contact pairs penetrate (closer than R1 + R2 with "
                           f"{angle}: skipped, no contact force)"]

    # pattern, ghosts, output -------------------------------------------------------------------
    def pattern(self):
        p = self.pattern_pairs
        return [self._pair_dofs(p)]

    def ghost_dofs(self):
        """Centerline DOFs of the candidates' e2 (read by ``evaluate``); remembered, so that
        ``begin_step`` knows when a new candidate needs more."""
        e2 = np.unique(self.pairs[:, 1])
        self._ghosted = e2[~np.isin(e2, self.owned)]
        return self.cl_dofs[self._ghosted].ravel()

    def report(self):
        return {"contact": dict(self.stats)}

    def step_attrs(self):
        """Per-step figures of the last converged step (log line, results.h5 attributes)."""
        s = self.stats
        attrs = {"contact_active_pairs": s["active_pairs"],
                 "contact_degenerate_pairs": s["degenerate_pairs"],
                 "contact_degenerate_penetrating": s.get("degenerate_penetrating", 0),
                 "contact_min_gap": np.nan if s["min_gap"] is None else s["min_gap"]}
        if self.line is not None:
            attrs["contact_line_active_points"] = s["line_active_points"]
        return attrs

    def nodal_fields(self, problem):
        """Contact forces −r_c on the end nodes, the point-contact pair list (force f_c w_p)
        and the smallest gap at each node (gathered on rank 0)."""
        asm = problem.assembler
        f = problem.nodal_forces(self.evaluate(asm.view(asm.U), problem.lam, False,
                                               every_candidate=True))
        res = self._last
        ok = np.isin(res.status, _CONVERGED)
        p = self._evaluation.geometry[ok]
        table = np.column_stack([p, res.xi[ok], res.eta[ok], res.gap[ok],
                                 res.force[ok] * self._wp[ok], res.point1[ok], res.point2[ok]])
        gaps = table[self._wp[ok] > 0.0][:, [0, 1, 4]]
        if self.line is not None:
            i, j = np.nonzero(self._line.weighted)
            gaps = np.concatenate([gaps, np.column_stack([self._evaluated[i],
                                                          self._line.gap[i, j]])])
        tables, gaps = self.mpi.gather(table), self.mpi.gather(gaps)
        if problem.rank != 0:
            return {}
        lay = problem.model.layout
        table, gaps = np.concatenate(tables), np.concatenate(gaps)
        # Smallest gap of the contact points at each element's nodes (NaN: none).
        gap = np.full(lay.n_nodes, np.nan)
        for col in (0, 1):
            nodes = lay.elements[gaps[:, col].astype(np.int64)]
            for k in range(3):
                gap[nodes[:, k]] = np.fmin(gap[nodes[:, k]], gaps[:, 2])
        return {"contact_force": f, "contact_gap": gap, "contact_pairs": table}

    def checkpoint(self):
        """State between steps for a restart: this rank's pairs (e1 owned) and histories."""
        return {"pairs": self.pairs, "pattern_pairs": self.pattern_pairs,
                **self.history.state("hist"), **self.line_history.state("line"),
                "stats": self.stats}

    def line_contact_since(self, step):
        """Line contact (as the scene now has it) applies from the restart at ``step``."""
        self.stats["line_contact_since_step"] = None if self.line is None else step

    def restore(self, state):
        """``checkpoint()`` rows of every rank of the stopped run: keep those whose e1 is owned
        here (any number of ranks), histories sorted by key."""
        def owned(p):
            return p[np.isin(p[:, 0], self.owned)]

        def mine(key):
            return np.isin(key // self.n_el, self.owned)

        self.history.restore(state, "hist", mine)
        self.line_history.restore(state, "line", mine)
        self._restored = True
        pairs = owned(state["pairs"])
        self._set_candidates(pairs, np.full(pairs.shape[0], -np.inf))  # evaluated until a search
        self.pattern_pairs = owned(state["pattern_pairs"])
        self.stats = {**self.stats, **state["stats"]}  # an older checkpoint lacks newer keys
