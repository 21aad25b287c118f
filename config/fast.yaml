# granwave — the paper's scenes at the largest timestep whose measured errors stay
# within 2 % (bench/results/timestep.md: dt = 2e-6 s, 3.3× faster than the paper's 5e-7;
# e_pp, e_pw, the single disk's flights and its period doubling within 1.3 % of the
# paper-timestep values). Chaotic main-system observables (peak U, τ) then differ from a
# paper-timestep run by about their own spread over collisions.
#   snakemake --cores 2 --configfile config/fast.yaml
accuracy: 0.02

seeds: [1]

systems:
  main:
    W: 16.0
    N: 800
    Gamma: [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0]
    f: [10.0]
  tube:
    W: 1.0
    N: 50
    Gamma: [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0]
    f: [10.0]

relax:
  steps: 250000        # the same 0.5 s of settling at dt = 2e-6

vibrate:
  periods: 30

figures:
  system: main
  U_t_gammas: [2.0, 3.0]
  spacetime_gamma: 3.0
  U_a_gammas: [2.0, 3.0, 4.0]
  c_t_gammas: [2.0, 3.0, 4.0]
