# Stepwise compression of the paper (Sec. "Geometrical test case"; Shapiro et al. 2014): a
# Pipeline embolization device, 2 × 24 wires, d_fd = 4.25 mm, l_fd = 20 mm, β = 68.8° from the
# axis (braiding angle 2β = 137.6°), r_w = 15 µm, n_if = 1, 299 elements per wire,
# E = 83,000 MPa, G = 41,500 MPa, wire–wire penalty ramped 1 → 8500; inside a tube of length
# 34 mm, inner diameter 4.5 mm and thickness 0.1 mm compressed to six segment radii (the
# paper's table; docs/surface.md explains why the transitions, not the plateaus, are centred).
# - Interweave amplitude A_p = 27 µm = 1.8 r_w, not the paper's A_p = r_w: with the phase π/4
#   the crossings sit √2 A_p apart, so A_p = r_w overlaps every crossing by 8.8 µm. That overlap
#   can be allowed (braid.interweave.allowed_overlap) and prestresses the braid as in the
#   paper, but in our runs Newton diverged from the first increment while the contact pushed
#   the 4,464 crossings apart (docs/validation.md). 27 µm (the same in the 133.6° and 141.6°
#   variants) leaves every crossing a clearance of 5.2–6.4 µm, above g0 = 3 µm where the
#   linear-quadratic law starts, so the braid is force-free at λ = 0; with 1.5 r_w (clearance
#   0.17 µm) all crossings start in the force range and the first increment did not converge.
# - Activation: k_t = 2 instead of the paper's 20. The activation is normalized, so every point
#   reaches its segment radius at λ = 1 either way; k_t = 20 puts 86 % of the compression into
#   the first 10 % of the load range, k_t = 2 spreads it (2.3× faster at λ = 0 than on average).
# - The braid sits in the middle of the tube (tube X = 7 … 27 mm), over segments 2–5 and the
#   inner halves of 1 and 6.
# - Ends as in cases/crimping/crimping.yaml (front ends: radial motion only, rotations and
#   tangents held; back ends held tangentially; coinciding front ends coupled).
# - Wire–tube: ε_C = 100 N/mm², both contacts with the C¹ linear-quadratic law, g0 = 3 µm.
# - Tube: the paper's 34 mm, extended at the back to 48 mm with the last segment's radius
#   (r0 = 2.25 mm, no compression there). Held axially at its front, the braid lengthens as it
#   is compressed (≈ 36 mm by ideal helices of constant wire length over these segments) and
#   would slide out of a 34 mm tube, where the contact force stops abruptly and Newton stalls
#   (the coarse variant stalled so at λ ≈ 0.73). k_x stays the paper's 20/34 mm⁻¹, so the
#   radius field over the first 34 mm changes by less than 1 µm; `plateau` (a check of
#   n ΔX_c + (n − 1) ΔX_trans = length) is left out: the length no longer equals the segments'
#   span.
# - Solver: max_gap_change 3 µm, max_increment 0.05 mm: the braid slides over its crossings in
#   nearly free modes, where the full Newton step overshoots the contact and cycles; the gap
#   limit keeps the contacts from being overrun without holding back the sliding. Line search
#   `basic`: `l2`, capped at λ = 1, needed the same steps and iterations on the coarse variant
#   (190 steps, 1522 against 1534 iterations) at two residual evaluations per iteration
#   (233 s against 145 s on 2 ranks).
# - max_range_entry 0.1: a crossing outside the force range (ḡ > g0) may enter it by at most
#   0.3 µm per Newton iteration. Without it a crossing went from 3.04 to 1.02 µm in one
#   iteration (0.7 N where equilibrium needs mN) and Newton cycled (docs/solver.md).
# - Stabilization (docs/solver.md): the increment in which the tube first touches the braid
#   (λ ≈ 0.035) does not converge without it in 30 iterations (the residual fell by a few per
#   cent per iteration). With the viscous stabilization it does (c = 0.01 N/mm²: Δλ = 1e-2 in
#   24 iterations). Relaxed after every step (the default), each state is an equilibrium:
#   with c = 0.01 the first relaxation repeats (c × 0.1, then × 0.32) did not converge; with
#   c = 0.1 they do with the gentler factor (drag 2.2e-2 → 7.8e-3 → 3.6e-3 → 1.1e-3 N in
#   repeats of 13–24 iterations). Without relaxation (`relax: final`) the drag carries the
#   braid onto another path: c = 1 stalled at λ = 0.121 (84 N of radial force at λ = 0.1),
#   c = 0.01 crept at Δλ ≈ 2e-4 by λ = 0.076. Relaxed strictly after every step, a step took
#   all 8 repeats (half of them failing at 30 iterations) and 5–8 minutes: relaxation_tolerance
#   0.05 keeps up to 5 % of the force scale of drag before λ = 1 (0.006–0.02 N against 13–29 N
#   of radial tube force, steps 13–19: no repeat, 21–43 s per step); λ = 1 is relaxed fully.
# - Status: not yet run to λ = 1 (docs/validation.md): on 2 ranks it reached λ = 0.0853 in 26
#   steps and 36 min, where step 27 converged at no Δλ down to 8e-5 because a contact point
#   at bent crossings was held by no element pair (fixed, docs/contact.md); it then reached
#   λ = 0.0927 in 30 steps, and step 31 converges too slowly at every Δλ tried (a ring of
#   crossings 14.2–14.3 mm along the wires); a run continues from its checkpoint with
#   `fdpetsc run cases/stepwise/stepwise.yaml --np 2 --restart`. Held at its wide (back)
#   end instead, the braid lengthens forward and ran to λ = 0.127 in 27 min; with a tube
#   extended 16 mm at the front for λ = 1 that is stepwise_wide_end.yaml.
# Variants of the braiding angle (the paper's ±4°): stepwise_133.6.yaml, stepwise_141.6.yaml.
title: stepwise compression (PED, braiding angle 137.6°)
braid:
  wires_per_family: 24
  radius: 2.125
  length: 20
  pitch_angle: 68.8
  wire_radius: 0.015
  interweave: {amplitude: 0.027, every: 1}
  elements_per_wire: 299
  material: {E: 83000, G: 41500}
node_sets:
  front: {braid: ends_start}
  back: {braid: ends_end}
boundary:
  - {set: front, fix: [x, z, rx, ry, rz, tx, ty, tz], frame: local}
  - {set: back, fix: [x], frame: local}
couplings:
  - {type: positional, pairs: coinciding_wire_ends, penalty: 1.0e3, tolerance: 0.05}
contact:
  beam_to_beam: {penalty: {start: 1, end: 8500}, candidates: opposite_families,
                 law: linear_quadratic, regularization: 0.003}
  beam_to_surface: {surface: tube, penalty: 100, law: linear_quadratic, regularization: 0.003}
surfaces:
  tube:
    type: tube
    axis: {start: [0, 0, -7], direction: [0, 0, 1]}
    length: 48
    inner_radius: 2.25
    thickness: 0.1
    motion:
      type: stepwise
      transition: 1.0625
      k_t: 2
      k_x: 0.588235
      segments:
        - {center: 2.83, radius: 1.00}
        - {center: 8.50, radius: 1.25}
        - {center: 14.17, radius: 1.50}
        - {center: 19.83, radius: 1.75}
        - {center: 25.50, radius: 2.00}
        - {center: 31.17, radius: 2.25}
solver:
  steps: 200
  max_step: 0.01
  max_iterations: 30
  easy_iterations: 10
  max_increment: 0.05
  max_gap_change: 0.003
  max_range_entry: 0.1
  line_search: basic
  stabilization: {damping: 0.1, relaxation_tolerance: 0.05}
output:
  dir: ../../out/stepwise
  every: 5
  monitors:
    - {name: front, set: front, quantity: displacement}
    - {name: back, set: back, quantity: displacement}
