# Load increments of the coarse tensile braid: the initial Δλ = 1/steps (the controller grows
# and cuts it) for 25, 50 and 100 steps; quantity the window diameter at 150 mm, error against
# the 100-step run. A few minutes:  fdpetsc study cases/studies/tensile_coarse_steps.yaml
base: ../tensile/tensile_coarse.yaml
out: ../../out/studies/tensile_coarse_steps
set:
  output.vtu: false
ladders:
  solver.steps: [25, 50, 100]
quantity: {name: diameter, qoi: braid_diameter}
tolerance: {relative: 1.0e-3}
