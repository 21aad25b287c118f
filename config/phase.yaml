# granwave — the (Γ, f) phase diagram of surface waves and their dispersion relation.
# A box twice as wide as the main scene (W = 32 cm) with the same 800 disks, i.e. a layer
# about 5 disks deep: f/2 waves then fit several wavelengths into the box, so λ = W/n is
# resolved more finely than in the 16-cm box, whose f = 10 Hz pattern is its n = 2 mode.
# Five frequencies whose periods hold a whole number of snapshots at dt = 2e-6 s (a first
# run with 15 and 30 Hz left them undetermined: 40 snapshots do not divide 33333 steps);
# Γ fine enough around the f/2 onset and the f/2 → f/4 change.
# The largest timestep of the measured accuracy front within 2 % (dt = 2e-6 s) and
# 60 periods: the 5-layer pile's transient reached 21-25 T at several points of a first
# 44-period run, which left fewer than the 28 steady periods the wave classifier needs;
# the detector searches the first half, so 60 periods always leave at least 30.
# Γ from 1.5 (below every f/2 onset of that run; 1.25 was as static as 1.5) to 6.
#   snakemake --cores 2 --configfile config/phase.yaml
accuracy: 0.02

seeds: [1]

systems:
  wide:
    W: 32.0
    N: 800
    Gamma: [1.5, 1.75, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0]
    f: [10.0, 12.5, 20.0, 25.0, 31.25]

relax:
  steps: 250000        # 0.5 s at dt = 2e-6

vibrate:
  periods: 60

figures:
  system: wide
