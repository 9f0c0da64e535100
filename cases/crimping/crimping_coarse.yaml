# Coarse variant of crimping.yaml for CI (tests/cases/): the same wire and cross-section with
# 2 × 6 wires, a third of the length (29.17 mm, 1.03 turns), 24 elements per wire, in a tube of
# twice that length compressed to an inner radius of 7.5 mm (instead of 6.0) by the same front;
# Δλ ≤ 0.02 moves the tube wall by at most ≈ 0.08 mm per step. Otherwise crimping.yaml.
title: radial crimping (coarse)
braid:
  wires_per_family: 6
  radius: 8.355
  length: 29.1667
  pitch_angle: 61.73
  wire_radius: 0.11
  interweave: {amplitude: 0.2, every: 1}
  elements_per_wire: 24
  material: {E: 206000, G: 81500}
node_sets:
  front: {braid: ends_start}
  back: {braid: ends_end}
  window: {braid: all, axial_window: [14.25, 14.92]}
boundary:
  - {set: front, fix: [x, z, rx, ry, rz, tx, ty, tz], frame: local}
  - {set: back, fix: [x], frame: local}
couplings:
  - {type: positional, pairs: coinciding_wire_ends, penalty: 1.0e4, tolerance: 0.4}
contact:
  beam_to_beam: {penalty: {start: 1, end: 500}, candidates: opposite_families,
                 law: linear_quadratic, regularization: 0.02}
  beam_to_surface: {surface: tube, penalty: 100, law: linear_quadratic, regularization: 0.02}
surfaces:
  tube:
    type: tube
    axis: {start: [0, 0, -14.5833], direction: [0, 0, 1]}
    length: 58.3333
    inner_radius: 9.0
    thickness: 0.1
    motion: {type: crimp_front, final_inner_radius: 7.5, front_width: 11.25,
             front_start: -7.9167, front_end: 103.3333}
solver:
  steps: 50
  max_step: 0.02
  max_iterations: 30
  max_increment: 0.5
  max_gap_change: 0.02
output:
  dir: ../../out/crimping_coarse
  every: 5
  monitors:
    - {name: front, set: front, quantity: displacement}
    - {name: back, set: back, quantity: displacement}
    - {name: window, set: window, quantity: position}
