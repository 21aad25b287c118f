# granwave — smoke profile: the whole DAG on small, short runs (about two minutes on 2 cores).
# Used by the end-to-end test: snakemake --cores 2 --configfile config/quick.yaml
# dt = 2e-6 s (the default's accuracy front at 2 %): a quarter of the paper's steps
accuracy: 0.02

seeds: [1]

systems:
  main:
    W: 4.0
    N: 100
    Gamma: [2.0, 3.0]
    f: [10.0]
  tube:
    W: 1.0
    N: 30
    Gamma: [3.0]
    f: [10.0]

relax:
  steps: 75000         # 0.15 s at dt = 2e-6

vibrate:
  periods: 10

analysis:  # too short to measure a transient: skip two periods, keep at least five
  transient: 2
  min_steady_periods: 5
  n_collisions: 5

figures:
  system: main
  U_t_gammas: [2.0, 3.0]
  periods_shown: 10
  spacetime_gamma: 3.0
  U_a_gammas: [2.0, 3.0]
  c_t_gammas: [2.0, 3.0]
