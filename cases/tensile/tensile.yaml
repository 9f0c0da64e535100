# Tensile test of the paper (Sec. "Tensile test case"; Jedwab & Clerc 1993): 2 × 12 wires,
# 3.1 turns (β = 61.73° from the axis), r_w = 0.11 mm, r_fd = 8.355 mm, l_fd = 87.5 mm,
# E = 206,000 MPa, ε_p = 500, 80 elements per wire (3,864 nodes, 23,256 DOFs). One end clamped,
# the other displaced axially until the braid is 150 mm long.
# Interweaving amplitude: 0.2 mm, not the paper's A_p = r_w. With its phase π/4 the crossings
# sit at ±45° of the sine, √2 A_p apart: A_p = 0.11 overlaps every crossing by 0.065 mm, and at
# 80 elements per wire 0.2 mm is the smallest round value that clears them all (fdpetsc check).
# G: the paper gives only E for this case; G = 81,500 MPa is its crimping value.
title: tensile test
braid:
  wires_per_family: 12
  radius: 8.355
  length: 87.5
  pitch_angle: 61.73
  wire_radius: 0.11
  interweave: {amplitude: 0.2, every: 1}
  elements_per_wire: 80
  material: {E: 206000, G: 81500}
node_sets:
  bottom: {braid: ends_start}
  top: {braid: ends_end}
  window: {braid: all, axial_window: [42.75, 43.75]}
# Ends: the bottom wire ends clamped; the top ends clamped too except for the prescribed axial
# displacement (62.5 mm: 87.5 → 150 mm). The paper shows the conditions only in a figure
# ("one end fully clamped", "a displacement prescribed in axial direction"); its reference,
# Jedwab & Clerc's helical springs, has rotationally constrained ends. With the top ends free
# in x, y and rotation each wire end swings towards the axis (a single helix pulled at one
# point of its circumference bends sideways) and the wires cut through each other.
boundary:
  - {set: bottom, fix: all}
  - {set: top, fix: [x, y, rx, ry, rz, tx, ty, tz], displace: [null, null, 62.5]}
# Contact: the C¹ linear-quadratic law (g0 = 0.02 mm) and the penalty ramped from 1 to the
# paper's ε_p = 500 at λ = 1. At the converged states the wires barely touch (min gap ≈ 0.013
# mm), but Newton's iterates pass through deep penetration: with ε_p = 500 from the start the
# first increments need Δλ ≈ 1e-4 (docs/contact.md), with the ramp the run takes 27 steps.
contact:
  beam_to_beam: {penalty: {start: 1, end: 500}, candidates: opposite_families,
                 law: linear_quadratic, regularization: 0.02}
solver:
  steps: 50
  max_iterations: 30
output:
  dir: ../../out/tensile
  every: 2
  monitors:
    - {name: top_force, set: top, quantity: reaction_force}
    - {name: top, set: top, quantity: displacement}
    - {name: window, set: window, quantity: position}
