# Radial crimping of the paper (Sec. "Compression test case"; Jedwab & Clerc 1993): the tensile
# braid (2 × 12 wires, 3.1 turns, β = 61.73°, r_w = 0.11 mm, r_fd = 8.355 mm, l_fd = 87.5 mm),
# 101 elements per wire, E = 206,000 MPa, G = 81,500 MPa, inside a rigid tube of length 175 mm
# and thickness 0.1 mm whose inner radius shrinks from 9 mm behind a compression front that
# travels along the axis.
# - Tube: the paper prints "inner diameter 9 mm", which cannot enclose a braid of radius
#   8.355 mm; it is the inner radius (DESIGN.md). The braid starts 10 mm inside the tube: held
#   axially at its front, it lengthens towards the back as it is compressed (to ≈ 137 mm at a
#   diameter of 12.8 mm by Jedwab & Clerc; 147.7 mm at λ = 1) and must stay inside the tube.
#   (A run with the braid in the middle of the tube stalled at λ ≈ 0.83 when its back end
#   left the tube.)
# - Compressed state (our choice; the paper does not print it): inner radius 6.0 mm, i.e. an
#   inner diameter of 12 mm, 72 % of the braid's outer diameter 16.7 mm.
# - Front: the paper's sigmoid cannot reach its target at λ = 1 (docs/surface.md); its intent is
#   implemented as `crimp_front` with width 11.25 mm (= 1/k_t read as a length), travelling
#   from 2 widths before the braid's front (tube X = 10 mm) to 4 widths past the tube's end,
#   so the braid is compressed over the whole load range; steps of Δλ ≤ 0.01 move the tube
#   wall by at most ≈ 0.15 mm per step.
# - Ends: as in the paper, the front wire ends move radially only (local tangential x and axial z
#   held) and the coinciding wire ends of the two families are coupled (only the front ends
#   coincide: with 3.1 turns the back ends of the two families are 72° apart). Unlike the paper
#   the front ends' rotations and tangents are held too and the back ends are held tangentially
#   (local x): with pinned front ends and free back ends every wire is a mechanism that only
#   wire contact holds. The paper's A_p = r_w overlaps every crossing, which prestresses its
#   braid into a structure; with a clear interweave (A_p = 0.2 mm as in the tensile case) Newton
#   meets singular tangents as soon as the tube touches.
# - Contact: wire–wire penalty ramped 1 → 500 (the paper's ε_p at λ = 1), wire–tube ε_C = 100
#   N/mm² (the paper gives none; a penetration of 1e-4 mm at 0.01 N/mm), both with the C¹
#   linear-quadratic law (g0 = 0.02 mm): with the linear law Gauss points touching the moving
#   tube switch in and out and Newton cycles.
# - Increments: max_gap_change 0.02 mm (a fifth of r_w) limits what the contacts see, and
#   max_increment only guards against a runaway (0.5 mm). A displacement limit of 0.05 mm
#   alone cut 1141 of the 2376 iterations of the full run: the braid's back end slides by up
#   to 0.5 mm per step as the braid lengthens (docs/solver.md).
title: radial crimping
braid:
  wires_per_family: 12
  radius: 8.355
  length: 87.5
  pitch_angle: 61.73
  wire_radius: 0.11
  interweave: {amplitude: 0.2, every: 1}
  elements_per_wire: 101
  material: {E: 206000, G: 81500}
node_sets:
  front: {braid: ends_start}
  back: {braid: ends_end}
  window: {braid: all, axial_window: [42.75, 43.75]}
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
    axis: {start: [0, 0, -10], direction: [0, 0, 1]}
    length: 175
    inner_radius: 9.0
    thickness: 0.1
    motion: {type: crimp_front, final_inner_radius: 6.0, front_width: 11.25,
             front_start: -12.5, front_end: 220}
solver:
  steps: 100
  max_step: 0.01
  max_iterations: 30
  max_increment: 0.5
  max_gap_change: 0.02
output:
  dir: ../../out/crimping
  every: 5
  monitors:
    - {name: front, set: front, quantity: displacement}
    - {name: back, set: back, quantity: displacement}
    - {name: window, set: window, quantity: position}
