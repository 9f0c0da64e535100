# How many elements per wire does the full tensile braid need for its axial force? The force at
# 150 mm of cases/tensile/tensile.yaml (2 × 12 wires, the paper's 80 elements per wire) for
# 80, 120 and 160 elements per wire, the error against the finest run (60 interpenetrate: the
# discretized interweave loses clearance). About 3 minutes on
# two cores (with LDLᵀ):
#   fdpetsc study cases/studies/tensile_elements.yaml --np 2
base: ../tensile/tensile.yaml
out: ../../out/studies/tensile_elements
set:
  output.vtu: false
ladders:
  braid.elements_per_wire: [80, 120, 160]
quantity: {name: axial_force, qoi: braid_axial_force}
tolerance: {relative: 1.0e-2}
