# granwave — the paper reproduction (J. Lee 1999). This is the one file a user edits.
# Every key, its unit and its default: granwave/schema.yaml. CGS units.
# Add a Gamma or an f below and rerun `snakemake --cores 2`: only the new points run.

# The largest timestep of the measured accuracy front whose errors stay within 2 %
# (bench/results/timestep.md: dt = 2e-6 s, 3.3x faster than the paper's 5e-7), so that
# two seeds fit the 30 minutes: every table carries a seed spread. What dt = 2e-6 s with
# 2 seeds costs against 1 seed at 1e-6 s, observable by observable:
# bench/results/dt_vs_seeds.md. `--config accuracy=0.01 'seeds=[1]'` is the former default.
accuracy: 0.02

seeds: [1, 2]

systems:
  # the main scene: about 80 disks wide and 10 deep, f = 10 Hz (T = 0.1 s)
  main:
    W: 16.0
    N: 800
    Gamma: [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0]
    f: [10.0]
  # the narrow-tube check: about 5 disks wide and 10 deep, between frictional side walls
  # as an experimental tube has them (bench/results/tube.md: walled and periodic piles
  # of depth 10 both move in period 1, noisily from Γ = 2.5, and double from Γ = 4)
  tube:
    W: 1.0
    N: 50
    Gamma: [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0]
    f: [10.0]
    walls: frictional

relax:
  steps: 250000        # 0.5 s of settling at dt = 2e-6 (the pile's rms speed stays below
                       # 1e-2 cm/s from 0.25-0.37 s on, 3 seeds: bench/out/convergence)

vibrate:
  # transients last 5-19 T (bench/results/convergence.md); 60 periods leave at least 40
  # steady ones: >= 20 steady landings even where the pile lands every 2 T (Γ = 4.5-5)
  periods: 60

figures:
  system: main
  U_t_gammas: [2.0, 3.0]      # Fig. 1
  spacetime_gamma: 3.0        # Fig. 2
  U_a_gammas: [2.0, 3.0, 4.0] # Fig. 3
  c_t_gammas: [2.0, 3.0, 4.0]
