# granwave — hysteresis of the f/2 onset at f = 10 Hz on the main system: Γ ramped up,
# each point started from the previous point's final state, then down again from the top
# (systems.<name>.branches: up, down), beside the independent starts from the relaxed pile.
# dt = 2e-6 s (accuracy 2 %), 60 periods per point: on 44 the independent start at
# Γ = 1.75 kept a transient of 18 T and too few steady periods for the wave classifier.
#   snakemake --cores 2 --configfile config/hysteresis.yaml
accuracy: 0.02

seeds: [1]

systems:
  main:
    W: 16.0
    N: 800
    Gamma: [1.25, 1.5, 1.625, 1.75, 1.875, 2.0, 2.5]   # fine around the onset (Γ ≈ 1.75–2)
    f: [10.0]
    branches: [independent, up, down]

relax:
  steps: 250000

vibrate:
  periods: 60

figures:
  system: main
