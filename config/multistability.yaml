# granwave — is the wave state at Γ = 5–6.5 (f = 10 Hz) set by the seed (multistability)
# or by the classifier? The main scene of config.yaml at three seeds and 100 periods, so
# that each run's two halves (about 45 steady periods each, above the classifier's 28) can
# be classified apart (issue 17, item 10; bench/multistability.py reads the results).
# dt = 2e-6 s (the accuracy front within 2 %, as the phase and hysteresis profiles): 12
# points of 120 periods at the default's 1e-6 s would take about 80 min on 2 cores.
#   snakemake --cores 2 --configfile config/multistability.yaml
accuracy: 0.02

seeds: [1, 2, 3]

systems:
  main:
    W: 16.0
    N: 800
    Gamma: [5.0, 5.5, 6.0, 6.5]
    f: [10.0]

relax:
  steps: 250000        # 0.5 s at dt = 2e-6, as config.yaml's 500000 at 1e-6

vibrate:
  periods: 100

figures:
  system: main
  U_t_gammas: [5.0, 6.0]
  spacetime_gamma: 6.0
  U_a_gammas: [5.0, 6.0]
  c_t_gammas: [5.0, 6.0]
