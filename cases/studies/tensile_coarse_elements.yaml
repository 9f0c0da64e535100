# How many elements per wire does the coarse tensile braid need? The window diameter (mean)
# at 150 mm of cases/tensile/tensile_coarse.yaml for 40, 60 and 80 elements per wire, the error
# measured against the finest run (no closed form: the Jedwab & Clerc model is a different
# idealization). About 10 minutes on two cores:
#   fdpetsc study cases/studies/tensile_coarse_elements.yaml
base: ../tensile/tensile_coarse.yaml
out: ../../out/studies/tensile_coarse_elements
set:
  output.vtu: false
ladders:
  braid.elements_per_wire: [40, 60, 80]
quantity: {name: diameter, qoi: braid_diameter}
tolerance: {relative: 1.0e-2}
