# granwave — why U decays between impacts (issue 20, item 1): the main scene with the
# per-disk contact forces and counts in every snapshot (vibrate.contact_forces), for
# bench/contact_rate.py (analysis/contact_rate.py): dU/dt = z j, contacts per disk times
# the mean horizontal deceleration per contact, and its closure against the series' dU/dt.
# f/2 waves at Γ = 2 and 3, f/4 at 4, none at 4.5 (the default profile's states).
# dt = 2e-6 s (accuracy 2 %); 34 periods with a fixed transient of 14 (the longest of the
# main runs' detected transients, bench/results/convergence.md) leave 20 steady periods.
#   .venv/bin/python bench/contact_rate.py            (or snakemake --configfile this)
accuracy: 0.02

seeds: [1]

systems:
  main:
    W: 16.0
    N: 800
    Gamma: [2.0, 3.0, 4.0, 4.5]
    f: [10.0]

relax:
  steps: 250000        # 0.5 s of settling at dt = 2e-6 (config/hysteresis.yaml)

vibrate:
  periods: 34
  contact_forces: true

analysis:
  transient: 14
  min_steady_periods: 10   # the default; 34 - 14 periods leave 20 (19.99… by the series)

figures:
  system: main
  U_t_gammas: [2.0, 3.0]
  spacetime_gamma: 3.0
  U_a_gammas: [2.0, 3.0, 4.0]
  c_t_gammas: [2.0, 3.0, 4.0]
