"""Penalty laws of frictionless contact, shared by beam-to-beam and beam-to-surface contact.

A law maps the gap g to the penalty potential Φ(g) and its derivatives; the contact force is
−Φ'(g) ≥ 0. ``law`` is an integer id (numba kernels branch on it), ``params`` a float array
whose first entry is the penalty parameter ε.
"""
import numba as nb
import numpy as np

# Penalty laws: law id selects Φ, params holds its parameters.
LAW_LINEAR = 0  # Φ = ½ ε_p ⟨ḡ⟩², params = [ε_p]
# C² linear-quadratic law, params = [ε_p, g0]: the force −Φ' = ε_p g0/2 (1 − ḡ/g0)² starts
# at ḡ = g0 with zero slope and joins the linear law ε_p (g0/2 − ḡ) at ḡ = 0 (value and
# slope continuous), so pairs switch on without the kink that makes Newton cycle.
LAW_LINEAR_QUADRATIC = 1

LAWS = {"linear": LAW_LINEAR, "linear_quadratic": LAW_LINEAR_QUADRATIC}


def law_parameters(name, eps, g0):
    """(law id, params array) for a scene's ``law`` name, penalty ε and regularization g0."""
    law = LAWS[name]
    return law, np.array([eps] if law == LAW_LINEAR else [eps, g0], dtype=np.float64)


@nb.njit(cache=True)
def penalty_law(law, params, g):
    """(Φ, Φ', Φ'') of the penalty law at the gap ḡ."""
    eps = params[0]
    if law == LAW_LINEAR:
        if g <= 0.0:
            return 0.5 * eps * g * g, eps * g, eps
        return 0.0, 0.0, 0.0
    if law == LAW_LINEAR_QUADRATIC:
        g0 = params[1]
        if g >= g0:
            return 0.0, 0.0, 0.0
        if g >= 0.0:
            u = 1.0 - g / g0
            return eps * g0 * g0 / 6.0 * u**3, -0.5 * eps * g0 * u * u, eps * u
        return (0.5 * eps * g * g - 0.5 * eps * g0 * g + eps * g0 * g0 / 6.0,
                eps * g - 0.5 * eps * g0, eps)
    raise ValueError("unknown penalty law id")


def activation_gap(name, g0):
    """The gap below which the law has force: g0 for ``linear_quadratic``, 0 for ``linear``."""
    return g0 if LAWS[name] == LAW_LINEAR_QUADRATIC else 0.0


def largest_gap_change(gap, dgap, g_act, limit):
    """max |Δg| over the contact points an increment brings into or moves within the force
    range: those whose gap before or after the (linearized) change Δg is below g_act + limit.
    Points that stay farther away may move freely (0.0 if there are none)."""
    gap, dgap = np.asarray(gap), np.asarray(dgap)
    near = np.minimum(gap, gap + dgap) <= g_act + limit  # NaN gaps (no surface) are never near
    return float(np.abs(dgap[near]).max()) if near.any() else 0.0


def gap_limit_margins(before, after, g_act, max_change, max_entry):
    """after − the lowest gap the step limits allow each point, for exact gaps ``after`` of a
    trial state (negative: the limit is broken). The limits are those that
    ``largest_gap_change`` and ``entry_scale`` impose on the linearized gaps: a point within
    the force range (g ≤ g_act) before may not close by more than ``max_change``; a point
    outside it or new (+inf before) may not enter it deeper than ``max_entry`` × g_act
    (deeper than g_act − max_change without ``max_entry``). None: that limit is off."""
    before, after = np.asarray(before), np.asarray(after)
    change = np.inf if max_change is None else max_change
    outside = (1.0 - max_entry) * g_act if max_entry is not None else g_act - change
    with np.errstate(invalid="ignore"):  # inf − inf: no point before (or after), no limit
        floor = np.where(before <= g_act, before - change, outside)
        margin = after - floor
    return np.where(np.isinf(after), np.inf, margin)


def entry_scale(gap, dgap, g_act, fraction):
    """The largest s ∈ (0, 1] for which no contact point outside the force range (g > g_act)
    enters it deeper than ``fraction`` of the range in the (linearized) change s Δg:

        g + s Δg ≥ (1 − fraction) g_act    for every point with g > g_act.

    Outside the range a point has neither force nor stiffness, so the Newton step, solved
    without it, carries the soft structure through the whole range in one go (a full PED
    crossing from 3.04 to 1.02 µm with g_act = 3 µm: 0.7 N where equilibrium needs a few mN),
    the next step pushes it back out, and Newton cycles. 1.0 for laws without a range
    (g_act = 0) and when no point enters that deep."""
    if g_act <= 0.0:
        return 1.0
    gap, dgap = np.asarray(gap), np.asarray(dgap)
    floor = (1.0 - fraction) * g_act
    deep = (gap > g_act) & (gap + dgap < floor)  # NaN gaps (no surface) never are
    return float(np.min((gap[deep] - floor) / -dgap[deep])) if deep.any() else 1.0
