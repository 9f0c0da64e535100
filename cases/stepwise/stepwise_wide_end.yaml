# stepwise.yaml held at its wide end: the back wire ends (in segment 5) keep only their
# radial motion, the front ends only lose the circumferential one, so the braid lengthens
# forward as it is compressed, and the tube's transitions, which push the braid towards the
# wide end, compress it against the held ends instead of pulling it from held front ends.
# Held so, the braid ran to λ = 0.127 in 27 min on 2 ranks, lengthening (front ends 2.1 mm
# forward) and following the tube, where the front-held case stalls at λ = 0.093
# (docs/validation_discussion.md). Lengthening to ≈ 36 mm against its held back end, it
# reaches ≈ 16 mm before the braid's start, so the tube starts 16 mm earlier (axis start
# z = −23, length 64, every segment centre + 16 mm): the same radius field over the braid's
# span, the first segment extended forward (k_x (l_MC − X) is unchanged, so every point of
# the original tube follows the same path in λ). Corners of the tube's meridian rounded
# (motion.rounding 0.25 mm, docs/surface.md): with the paper's sharp corners this scene
# stalled at λ = 0.136, the largest residual in the tube contact of a ring of nodes 0.02 mm
# behind the back end of the 3–4 transition. Everything else: stepwise.yaml.
# Relaxed only at λ = 1 (stabilization.relax: final): by λ = 0.128 the relaxation repeats
# after every step no longer converged even for 2 % less damping (the tangent without the
# viscous term had negative eigenvalues, non-axisymmetric modes), so the intermediate states
# keep the drag of their own step (1–3e-2 N); easy_iterations 20 (25 from step 94) lets Δλ
# grow again after the 13–25-iteration steps this takes.
# path_rtol 0.05: at λ = 0.1497 (step 49) every increment cycled with |R| ≈ 1e-4–1e-3 N at
# a 21° crossing next to a node, where the distance of the two wires has two minima 9 µm
# apart, 15 nm apart in gap, each existing in every other Newton iterate (point contact is
# ill-posed there; line contact would be the remedy); with 0.01 (≈ 2e-3 N) the run went on
# to λ = 0.2349 (step 84); from step 86, 0.05 (≈ 1e-2 N, the drag the states keep anyway).
# The steps before λ = 1 converge to it, the last to rtol.
# line_contact from step 87 (a restart may add it): at λ = 0.2351 (step 86) every increment
# failed where two wires lying along each other (20° crossings of the banded rings) were
# driven into each other by every Newton step, a point contact with no stiffness in the
# flat valley of their distance. Line contact below 20°, blended up to 30° (the braid's
# crossings start at 42°), 16 Gauss points per element (≈ 12 µm apart).
# max_damping 1.0 (adaptive damping, docs/solver.md): at λ ≈ 0.16–0.175 the tangent with
# c = 0.1 has 8–49 negative eigenvalues (rings of near-parallel wires) and every increment
# failed, down to Δλ = 8e-5; with c = 0.3 it had none and the steps converged again. c is
# raised × 3 from the second failed attempt of an increment on and lowered after 4 easy steps.
# Status: not yet run to λ = 1 (docs/validation.md): it reached λ = 0.319 with line contact
# added at step 87; run from λ = 0 with it (2026-12-23) it stalled at λ = 0.175, in rings of
# near-parallel wires; with max_damping it passes there and stalls at λ = 0.192 (24 steps,
# 30 min on 2 ranks), held by the drag millimetres of sliding away from equilibrium;
# restarted with max_iterations 100 (`--restart --set solver.max_iterations=100`) it went on
# to λ = 0.209 (steps of 12–91 iterations). There it continued with the damping per unit of λ
# and momentum (docs/solver.md "Pseudo-time", "Momentum": the drag had been resisting the
# braid's lengthening, a third of the tube's radial force), to λ = 0.257, and, with the line
# contact blended at 30–40° (a point contact of near-parallel wires whose history normal said
# they had passed through each other), to λ = 0.2587 (2026-12-23, docs/validation.md), where
# that point contact stalled it; such a point now takes the side of its line contact
# (docs/contact.md), and the stalled increment converges. With the history of a point handed
# across a node and Gauss points judged only where the wires touch (docs/contact.md) it went
# on to λ = 0.5484 (step 263, 2026-12-24, docs/validation.md), ≈ 2.4e-3 of λ per minute at
# max_step 0.002 (0.001: half that; 0.005: slower, its larger steps failing). Steps 233–263
# carry a spurious force of a stale history normal (docs/validation.md); with histories kept
# only while a pair is a candidate and holds a point, and crossings judged only where the
# wires touch (docs/contact.md), it went on from there to λ = 0.9685 (step 475, 2026-12-24). To continue:
#   fdpetsc run cases/stepwise/stepwise_wide_end.yaml --np 2 --restart \
#     --set solver.steps=1000 --set solver.max_step=0.002 --set solver.max_iterations=30 \
#     --set "solver.stabilization={damping: 0.01, relax: final, pseudo_time: load_factor, momentum: 0.9}" \
#     --set "contact.beam_to_beam.line_contact.shift_angles=[30, 40]"
title: stepwise compression (PED, braiding angle 137.6°, held at its wide end)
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
  - {set: front, fix: [x], frame: local}
  - {set: back, fix: [x, z, rx, ry, rz, tx, ty, tz], frame: local}
couplings:
  - {type: positional, pairs: coinciding_wire_ends, penalty: 1.0e3, tolerance: 0.05}
contact:
  beam_to_beam: {penalty: {start: 1, end: 8500}, candidates: opposite_families,
                 law: linear_quadratic, regularization: 0.003,
                 line_contact: {shift_angles: [20, 30], gauss_points: 16}}
  beam_to_surface: {surface: tube, penalty: 100, law: linear_quadratic, regularization: 0.003}
surfaces:
  tube:
    type: tube
    axis: {start: [0, 0, -23], direction: [0, 0, 1]}
    length: 64
    inner_radius: 2.25
    thickness: 0.1
    motion:
      type: stepwise
      transition: 1.0625
      rounding: 0.25
      k_t: 2
      k_x: 0.588235
      segments:
        - {center: 18.83, radius: 1.00}
        - {center: 24.50, radius: 1.25}
        - {center: 30.17, radius: 1.50}
        - {center: 35.83, radius: 1.75}
        - {center: 41.50, radius: 2.00}
        - {center: 47.17, radius: 2.25}
solver:
  steps: 200
  max_step: 0.01
  max_iterations: 30
  path_rtol: 0.05
  easy_iterations: 25
  max_increment: 0.05
  max_gap_change: 0.003
  max_range_entry: 0.1
  line_search: basic
  stabilization: {damping: 0.1, relax: final, max_damping: 1.0}
output:
  dir: ../../out/stepwise_wide_end
  every: 5
  monitors:
    - {name: front, set: front, quantity: displacement}
    - {name: back, set: back, quantity: displacement}
