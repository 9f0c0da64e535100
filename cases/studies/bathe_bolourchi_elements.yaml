# How many elements does the 45° bend need? The tip position of cases/examples/bathe_bolourchi.yaml
# (tip load 600 along z) for 2 … 16 elements, against the exact Simo–Reissner solution of
# the same rod (tests/references/bathe_bolourchi.py: reissner_tip_position(600), solve_bvp,
# J = 0.141, shear areas 5/6). About 15 s:  fdpetsc study cases/studies/bathe_bolourchi_elements.yaml
base: ../examples/bathe_bolourchi.yaml
out: ../../out/studies/bathe_bolourchi_elements
set:
  output.vtu: false
ladders:
  beams[0].elements: [2, 4, 8, 16]
quantity: {name: tip, qoi: final_monitor, monitor: tip}
reference: [46.896430964517, 15.560215700719, 53.605475636866]
tolerance: {relative: 1.0e-3}
