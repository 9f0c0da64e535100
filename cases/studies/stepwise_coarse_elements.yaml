# Elements per wire of the coarse stepwise braid: 40, 60 (the case file's) and 90; quantity
# the MCR of each of the three segments at λ = 1, error against 90 elements per wire. About
# 10 minutes on two ranks:
#   fdpetsc study cases/studies/stepwise_coarse_elements.yaml --np 2
base: ../stepwise/stepwise_coarse.yaml
out: ../../out/studies/stepwise_coarse_elements
set:
  output.vtu: false
ladders:
  braid.elements_per_wire: [40, 60, 90]
quantity: {name: MCR, qoi: segment_mcr, segments: [1, 2, 3]}
tolerance: {relative: 1.0e-2}
