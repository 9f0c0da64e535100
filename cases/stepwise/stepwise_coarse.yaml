# Coarse variant of stepwise.yaml for CI (tests/cases/): the PED's wire and braid cross-section
# (r_fd = 2.125 mm, β = 68.8°, r_w = 15 µm) with 2 × 8 wires, 6 mm long, 60 elements per wire,
# A_p = 1.5 r_w (clearance 1.7 µm at this mesh), in a tube compressed to three segments (radii
# 1.85, 1.95, 2.05 mm; transitions 0.6 mm, centres 3.4 mm apart, as if 3 plateaus of 3.0 mm and
# 2 transitions filled a 10.2 mm tube). The tube is 14 mm long, extended at the back with the
# last segment's radius (k_x = 20/10.2 mm⁻¹ kept): in a 10.2 mm tube the lengthening braid's
# back ends slid past the tube's end at λ ≈ 0.73, where the contact force stops and Newton
# stalled. The wire–wire penalty ramps to 500 instead of 8500: with 8500 the coarse braid
# needed steps of Δλ ≈ 1e-3 past λ = 0.15 (that run was also in the short tube). Solver
# settings as in stepwise.yaml. 190 steps, 1534 Newton iterations, 1 cut, 2.4 min on 2 ranks.
title: stepwise compression (coarse)
braid:
  wires_per_family: 8
  radius: 2.125
  length: 6
  pitch_angle: 68.8
  wire_radius: 0.015
  interweave: {amplitude: 0.0225, every: 1}
  elements_per_wire: 60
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
  beam_to_beam: {penalty: {start: 1, end: 500}, candidates: opposite_families,
                 law: linear_quadratic, regularization: 0.003}
  beam_to_surface: {surface: tube, penalty: 100, law: linear_quadratic, regularization: 0.003}
surfaces:
  tube:
    type: tube
    axis: {start: [0, 0, -2.1], direction: [0, 0, 1]}
    length: 14.0
    inner_radius: 2.25
    thickness: 0.1
    motion:
      type: stepwise
      transition: 0.6
      k_t: 2
      k_x: 1.960784
      segments:
        - {center: 1.7, radius: 1.85}
        - {center: 5.1, radius: 1.95}
        - {center: 8.5, radius: 2.05}
solver:
  steps: 100
  max_step: 0.01
  max_iterations: 30
  max_increment: 0.05
  max_gap_change: 0.003
  line_search: basic
output:
  dir: ../../out/stepwise_coarse
  every: 10
  monitors:
    - {name: front, set: front, quantity: displacement}
    - {name: back, set: back, quantity: displacement}
