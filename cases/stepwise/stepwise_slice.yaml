# A 6 mm slice of the PED (cases/stepwise/stepwise.yaml) for studying its solver cheaply: the
# same wires, crossings, tube, contact and solver settings, the braid 6 mm long with the full
# case's element size (90 elements per wire, 52,272 DOFs, ~0.5 s per Newton iteration on 2
# ranks), at tube X = 7–13 mm (segments 2–3). It showed the Newton cycle at the edge of the
# force range that `solver.max_range_entry` removes, and ran to λ = 1 in 170 steps, 4,438
# iterations, 4 cuts and 30 min on 2 ranks, with 5.0e-3 N of drag left after the strict
# relaxation at λ = 1 (docs/validation_discussion.md). Its coverage is no PED result: the
# slice slides and lengthens, with no rest of the braid to hold it.
title: stepwise compression, 6 mm slice of the PED (solver study)
braid:
  wires_per_family: 24
  radius: 2.125
  length: 6
  pitch_angle: 68.8
  wire_radius: 0.015
  interweave: {amplitude: 0.027, every: 1}
  elements_per_wire: 90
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
  dir: ../../out/stepwise_slice
  every: 5
  monitors:
    - {name: front, set: front, quantity: displacement}
    - {name: back, set: back, quantity: displacement}
