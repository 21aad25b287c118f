# granwave — the paper's main scene, quickly: Γ = 2, 3, 4 on the main
# system (the three Γ whose seed-to-seed spread bench/convergence.py measures) and the
# narrow tube, at the largest timestep of the measured accuracy front within 2 %
# (bench/results/timestep.md: dt = 2e-6 s, 3.3x faster than the paper's 5e-7; e_pp, e_pw,
# the single disk's flights and its period doubling within 1.3 %), 44 periods and a
# relaxation of 0.4 s (the 800-disk pile's rms speed stays below 1e-2 cm/s from 0.25-0.37 s
# on, 3 seeds). The transient is not detected but fixed at 16 periods, the longest the
# detector measured at these Γ on the default profile's 60-period runs: on a 40-period run
# it searches only the first 20 and cut Γ = 2 at 8 T, where the f/2 pattern still builds
# up (bench/results/convergence.md shows the same at 30 periods). 16 + 28: the wave
# classifier's 28 steady periods. LAMMPS: 1.07x faster than LIGGGHTS on whole points of this pile
# (bench/results/engine_workload.md). On 2 cores about 4 min of Snakemake time where the engine runs
# this pile at 3e4 steps/s; 8.2 min at 1.18e4 (README, How long it takes).
#   snakemake --cores 2 --configfile config/fast.yaml
accuracy: 0.02

seeds: [1]

systems:
  main:
    W: 16.0
    N: 800
    Gamma: [2.0, 3.0, 4.0]
    f: [10.0]
  tube:
    W: 1.0
    N: 50
    Gamma: [2.0, 3.0, 4.0, 5.0]
    f: [10.0]
    walls: frictional

relax:
  steps: 200000        # 0.4 s at dt = 2e-6

vibrate:
  periods: 44

analysis:
  transient: 16

figures:
  system: main
