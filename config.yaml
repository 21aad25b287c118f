# granwave — the paper reproduction (J. Lee 1999). This is the one file a user edits.
# Every key, its unit and its default: granwave/schema.yaml. CGS units.
# Add a Gamma or an f below and rerun `snakemake --cores 2`: only the new points run.

seeds: [1]

systems:
  # the main scene: about 80 disks wide and 10 deep, f = 10 Hz (T = 0.1 s)
  main:
    W: 16.0
    N: 800
    Gamma: [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0]
    f: [10.0]
  # the narrow-tube check: about 5 disks wide and 10 deep
  tube:
    W: 1.0
    N: 50
    Gamma: [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0]
    f: [10.0]

relax:
  steps: 1000000       # 0.5 s of settling at the paper's timestep

vibrate:
  periods: 30

figures:
  system: main
  U_t_gammas: [2.0, 3.0]      # Fig. 1
  spacetime_gamma: 3.0        # Fig. 2
  U_a_gammas: [2.0, 3.0, 4.0] # Fig. 3
  c_t_gammas: [2.0, 3.0, 4.0]
