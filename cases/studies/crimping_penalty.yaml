# Tube penalty of the full crimping case (cases/crimping/crimping.yaml, 2 × 12 wires,
# 101 elements per wire): ε_C = 30, 100, 300 N/mm²; quantity the average radial pressure at
# λ = 1, error against ε_C = 300. About 18 minutes on two cores (with LDLᵀ):
#   fdpetsc study cases/studies/crimping_penalty.yaml --np 2
base: ../crimping/crimping.yaml
out: ../../out/studies/crimping_penalty
set:
  output.vtu: false
ladders:
  contact.beam_to_surface.penalty: [30, 100, 300]
quantity: {name: pressure, qoi: surface_pressure}
tolerance: {relative: 1.0e-2}
