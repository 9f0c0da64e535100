"""The hard-case stability suite (fdpetsc issue 8, item 4).

Each module pins one situation that breaks naive solvers; each test asserts finite results, no
crossings where contact is involved, and either convergence to λ = 1 or a clean, explained stop
(exit 1, run.json status ``failed`` with the controller's message, every converged step kept:
``_outcome.py``). Cases that expose a defect of the package are ``xfail(strict=True)`` with the
diagnosis as the reason, so fixing the defect turns them into failures to be un-marked.

- ``test_large_rotations``: rotations beyond π in one increment — a cantilever rolled up by a
  prescribed tip rotation (Δθ = 1.5π per step: the increment's rotation vector is the one
  nearest Δλ θ, not the principal log; unit test of that choice against SciPy) and by a dead
  end moment of one and one and a half turns requested in one increment.
- ``test_huge_increment_crossing``: two crossing wires pressed 20–40 r_w through each other in
  one step; the history normal keeps them apart (gap ≥ −0.1 r_w, sides unchanged), 1 and 2 ranks.
- ``test_near_parallel``: wires crossing at 1° (below ``min_angle``: skipped, counted, their
  overlap reported as penetrating; pressed through, the crossing is rejected and the run stops
  cleanly before it) and 5° (above: point contact, light and deep press).
- ``test_stiff_wall``: a wire pressed into the tube wall with ε_C = 1e6 … 1e10 against
  g = −F/(ε_C L) up to 1e10 (the round-off floor sees the penalty), 1 and 2 ranks; the progress
  line's surface attributes are the step's own.
- ``test_braid_crimp``: a 2 × 4 braid crimped to 25 % of its diameter, uniform and crimp front;
  no crossing at any step, checked on sampled centerlines independently of the contact code.
- ``test_step_cuts``: cuts provoked (max_iterations 4) and recovered to the uncut answer; a
  hopeless case (2 ranks) failing cleanly with every converged step readable, VTU included.
- ``test_thin_wires``: 15 µm wires with 300 elements against the elastica, 1 and 2 ranks, with
  atol = 0 and 10 mm from the origin (the round-off floor sees the coordinates).
- ``test_round_off_floor``: the floor accepts the round-off plateaus of the thin wire and the
  stiff wall and refuses those states perturbed by ±1e-12 mm or 1e-4 in λ.
"""
