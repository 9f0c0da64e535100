# Tube penalty of the coarse stepwise braid: ε_C = 30, 100, 300 N/mm²; quantity the MCR of
# each of the three segments at λ = 1, error against ε_C = 300. About 12 minutes on two ranks:
#   fdpetsc study cases/studies/stepwise_coarse_penalty.yaml --np 2
base: ../stepwise/stepwise_coarse.yaml
out: ../../out/studies/stepwise_coarse_penalty
set:
  output.vtu: false
ladders:
  contact.beam_to_surface.penalty: [30, 100, 300]
quantity: {name: MCR, qoi: segment_mcr, segments: [1, 2, 3]}
tolerance: {relative: 1.0e-2}
