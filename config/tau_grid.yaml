# granwave — τ against Γ on a fine grid (issue 20, item 2): the source finds τ not
# monotonic in Γ, a small step in Γ changing it tenfold. The main scene (W = 16, N = 800)
# at f = 10 Hz on a 0.1 grid over Γ = 1.5–5, three seeds, with the per-disk contact forces
# in every snapshot (vibrate.contact_forces), so that each point also reports what sets
# its decay (observable ContactRate: contacts per disk z and the share of U one contact
# removes k, from each U peak to the next landing) beside τ, τ_decay, the wave state and
# the pile's motion class.
# dt = 2e-6 s (accuracy 2 %, as config/contacts.yaml and bench/model_variants.py) and
# 44 periods with a fixed transient of 14 (the longest of the main runs' detected
# transients, bench/results/convergence.md): 30 steady periods, the wave classifier's 28
# and more. Cost at the measured 3.3–3.6 s of engine a main period (bench/model_variants.py
# on an idle machine): about 150 s a point, 108 points, 4.5 CPU-hours. Measured: seed 1 in
# 56 min, seeds 2-3 in 141 min on 2 cores (the suite beside it for an hour; README).
#   snakemake --cores 2 --configfile config/tau_grid.yaml
accuracy: 0.02

seeds: [1, 2, 3]

systems:
  main:
    W: 16.0
    N: 800
    Gamma: [1.5, 1.6, 1.7, 1.8, 1.9, 2.0, 2.1, 2.2, 2.3, 2.4, 2.5, 2.6, 2.7, 2.8, 2.9,
            3.0, 3.1, 3.2, 3.3, 3.4, 3.5, 3.6, 3.7, 3.8, 3.9, 4.0, 4.1, 4.2, 4.3, 4.4,
            4.5, 4.6, 4.7, 4.8, 4.9, 5.0]
    f: [10.0]

relax:
  steps: 250000        # 0.5 s of settling at dt = 2e-6 (config/contacts.yaml)

vibrate:
  periods: 44
  contact_forces: true

analysis:
  transient: 14

figures:
  system: main
  U_t_gammas: [2.0, 3.0]
  spacetime_gamma: 3.0
  U_a_gammas: [2.0, 3.0, 4.0]
  c_t_gammas: [2.0, 3.0, 4.0]
