# Tube penalty of the coarse crimping braid: ε_C = 30, 100, 300 N/mm²; quantity the average
# radial pressure at λ = 1, error against ε_C = 300. A few minutes:
#   fdpetsc study cases/studies/crimping_coarse_penalty.yaml
base: ../crimping/crimping_coarse.yaml
out: ../../out/studies/crimping_coarse_penalty
set:
  output.vtu: false
ladders:
  contact.beam_to_surface.penalty: [30, 100, 300]
quantity: {name: pressure, qoi: surface_pressure}
tolerance: {relative: 1.0e-2}
