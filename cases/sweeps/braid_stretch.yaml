# The tensile braid of cases/examples/braid_stretch.yaml (stretched by 7 %, no contact) for
# two pitch angles and two wire counts: its axial force and diameter at the end of the stretch.
# Four points, about a minute:  fdpetsc sweep cases/sweeps/braid_stretch.yaml
# As a Slurm job array:         fdpetsc sweep cases/sweeps/braid_stretch.yaml --slurm
base: ../examples/braid_stretch.yaml
out: ../../out/sweeps/braid_stretch
set:
  output.vtu: false
parameters:
  braid.pitch_angle: [57.0, 61.73]
  braid.wires_per_family: [10, 12]
quantities:
  - {name: axial_force, qoi: braid_axial_force}
  - {name: diameter, qoi: braid_diameter}
  - {name: diameter_min, qoi: braid_diameter, statistic: min}
