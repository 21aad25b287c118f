# granwave — hysteresis of the f/2 onset at f = 10 Hz on the main system: Γ ramped up,
# each point started from the previous point's final state, then down again from the top
# (systems.<name>.branches: up, down), beside the independent starts from the relaxed pile.
# dt = 2e-6 s (accuracy 2 %), 44 periods per point.
#   snakemake --cores 2 --configfile config/hysteresis.yaml
accuracy: 0.02

seeds: [1]

systems:
  main:
    W: 16.0
    N: 800
    Gamma: [1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0]
    f: [10.0]
    branches: [independent, up, down]

relax:
  steps: 250000

vibrate:
  periods: 44

figures:
  system: main
