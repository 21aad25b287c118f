# The one source of truth for granwave's configuration: every key, its type, its unit and
# its default. config.yaml (and the profiles in config/) only override what differs.
# CGS units throughout. Validated by granwave.config.load_config before any job starts.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: granwave configuration
type: object
additionalProperties: false
required: [systems]
properties:
  particles:
    type: object
    additionalProperties: false
    default: {}
    properties:
      radius_mean:
        description: Mean disk radius (cm).
        type: number
        exclusiveMinimum: 0
        default: 0.1
      radius_std:
        description: Standard deviation of the Gaussian radius distribution (cm).
        type: number
        minimum: 0
        default: 0.02
      radius_cut_sigma:
        description: >
          The Gaussian is truncated to mean ± cut·std (redrawn outside); mean − cut·std must
          stay > 0. Reported in every run's metadata.
        type: number
        exclusiveMinimum: 0
        default: 3.0
      areal_density:
        description: Areal mass density ρ (g/cm²); m = ρ π a².
        type: number
        exclusiveMinimum: 0
        default: 5.0
  contact:
    type: object
    additionalProperties: false
    default: {}
    properties:
      k_n:
        description: Normal spring constant (dyn/cm).
        type: number
        exclusiveMinimum: 0
        default: 1.0e+7
      k_s:
        description: Shear (history) spring constant (dyn/cm).
        type: number
        exclusiveMinimum: 0
        default: 1.0e+7
      gamma_n:
        description: Mass-scaled normal damping γ (1/s); F = −γ m_e v_n.
        type: number
        minimum: 0
        default: 1.0e+4
      mu:
        description: Coulomb friction coefficient (disk–disk and disk–plate).
        type: number
        minimum: 0
        default: 0.2
      shear_history:
        description: >
          What a contact's history spring keeps once the contact slides. rescaled: LAMMPS's
          rule (gran/hooke/history, wall/gran), the stored shear displacement is rescaled to
          the Coulomb limit μ|F_n|/k_s (LIGGGHTS resets it likewise). total: the source's
          rule, the contact's total shear displacement δs is kept, F_s = −sign(δs)
          min(k_s|δs|, μ|F_n|), so after a reversal the force stays at the cap until δs is
          back below μ|F_n|/k_s (LAMMPS only: a plugin compiled from plugins/totalshear,
          which needs cmake and g++).
        enum: [rescaled, total]
        default: rescaled
      rotation:
        description: >
          Whether the disks spin. true: each disk has its spin and moment of inertia
          ½ m a² (LAMMPS fix nve/sphere disc, LIGGGHTS fix nve/sphere), so a contact's
          shear force also torques it and a disk slid on the plate ends rolling at 2/3 of
          its speed. false: translation only (fix nve): spins stay zero and torques are
          never integrated, as for disks of infinite moment of inertia, so the shear force
          only resists the contacts' relative translation and a disk slid on the plate
          decelerates at μg until it stops. For measuring what rotation does to the
          observables (bench/model_variants.py), or a cheaper model where it does nothing.
        type: boolean
        default: true
  gravity:
    description: Gravitational acceleration g (cm/s²), pointing down (−y).
    type: number
    exclusiveMinimum: 0
    default: 981.0
  timestep:
    description: >
      MD timestep (s). The paper's 5e-7 s resolves the shortest contact (two of the
      smallest disks, 1.1e-4 s) in about 220 steps and a mean disk–disk contact in 620.
    type: number
    exclusiveMinimum: 0
    default: 5.0e-7
  accuracy:
    description: >
      Instead of a timestep: the tolerated relative error of the observables that
      bench/timestep.py measures against the paper's timestep (restitution, the single
      disk's flights, peak U, τ). Resolves to the largest timestep of the measured front
      (granwave/data/timestep_front.csv) that meets it; recorded in every run's params.
      null: use timestep.
    type: [number, "null"]
    exclusiveMinimum: 0
    default: null
  relax:
    type: object
    additionalProperties: false
    default: {}
    properties:
      steps:
        description: >
          Steps of settling on the fixed plate (once per system and seed). Their time,
          steps × timestep, must be at least 1.5 free falls from the insertion height, and
          the pile is measured settled at the end (guards.settled_*), else the run stops.
        type: integer
        minimum: 1
        maximum: 2147483647
        default: 1000000
      pack_fraction:
        description: >
          Area fraction of the random insertion region; its height is
          N <π a²> / (W · pack_fraction) unless a system sets insert_height. Random
          sequential insertion jams near 0.547, so at most 0.45 is allowed.
        type: number
        exclusiveMinimum: 0
        maximum: 0.45
        default: 0.3
      thermo_every:
        description: Steps between rows of the relaxation's kinetic-energy log.
        type: integer
        minimum: 1
        default: 10000
  vibrate:
    type: object
    additionalProperties: false
    default: {}
    properties:
      periods:
        description: Vibration periods simulated per (Γ, f) point.
        type: number
        exclusiveMinimum: 0
        default: 30
      series_interval:
        description: >
          Time (s) between rows of the in-engine time series (U, p, plate, centre of
          mass), whatever the timestep: the default 5e-5 s (100 paper steps) resolves a
          mean disk–disk contact (3.1e-4 s) in 6 samples and a disk–plate impact (5e-4 s)
          in 10.
        type: number
        exclusiveMinimum: 0
        default: 5.0e-5
      dumps_per_period:
        description: Per-atom snapshots per vibration period (fields, U_a, waves).
        type: integer
        minimum: 1
        default: 40
      contact_forces:
        description: >
          Opt-in (issue 20, item 1): each snapshot also carries every disk's horizontal
          force fx (dyn; all its contacts, the plate's friction included: gravity is
          vertical) and its contact count, c_contacts (disk-disk overlaps, LAMMPS compute
          contact/atom) and v_plate_contact (1 where the disk overlaps the plate, y - a
          below the plate, the wall's own contact test), for bench/contact_rate.py
          (analysis/contact_rate.py). Recorded in a run's parameters only when true.
          LAMMPS only.
        type: boolean
        default: false
      checkpoint_periods:
        description: >
          Write an engine restart every this many periods (0: never). A killed run started
          again (snakemake --rerun-incomplete) resumes from the last one. LAMMPS only;
          checkpointed runs use the plate frame (engine.frame auto), whose oscillating
          gravity follows the restored simulation time, where a wiggling wall would restart
          its phase.
        type: number
        minimum: 0
        default: 0
  engine:
    type: object
    additionalProperties: false
    default: {}
    properties:
      name:
        description: >
          Simulation engine: lammps (the pinned PyPI wheel) or liggghts (Debian's
          LIGGGHTS-PUBLIC 3.8.0, plate frame only, one rank).
        enum: [lammps, liggghts]
        default: lammps
      frame:
        description: >
          Frame of the vibrated run. lab: the plate wiggles (LAMMPS wall/gran wiggle).
          plate: the plate rests at y = 0 and gravity carries its acceleration,
          g (1 + Γ cos 2πft); exactly equivalent, the analysis adds the plate's position
          and velocity back. auto: lab for LAMMPS, plate for LIGGGHTS (whose primitive walls
          cannot move).
        enum: [auto, lab, plate]
        default: auto
      wall_style:
        description: >
          How LAMMPS computes the plate and the side walls (LIGGGHTS runs its own walls).
          plugin: fix wall/gran/total of the project's plugin (plugins/totalshear, built
          on first use with cmake and g++) in the run's shear rule; with rescaled it does
          wall/gran granular's arithmetic operation for operation, so the series and dumps
          are LAMMPS's own to the last bit, in a loop that makes a main-scene step 1.16x
          faster (bench/results/wall_style.md). lammps: LAMMPS's own fix wall/gran
          granular hooke ... linear_history ... mass_velocity (rescaled rule only): the
          reference the plugin is checked against.
        enum: [plugin, lammps]
        default: plugin
      mpi_ranks:
        description: MPI ranks per engine run (1 runs without mpirun).
        type: integer
        minimum: 1
        default: 1
  guards:
    type: object
    additionalProperties: false
    default: {}
    properties:
      max_speed_factor:
        description: >
          The engine halts with an error when any disk is faster than this many times the
          scene's speed scale (the peak plate speed when vibrating, the free-fall speed
          from the insertion height when relaxing): a kinetic-energy blow-up.
        type: number
        exclusiveMinimum: 1
        default: 20
      min_steps_per_contact:
        description: >
          The timestep must resolve the shortest contact (two of the smallest disks) in at
          least this many steps. Velocity Verlet is unstable near ω dt = 2 (about 1.6 steps
          per contact) and loses restitution accuracy well before: see bench/timestep.py.
        type: number
        exclusiveMinimum: 0
        default: 10
      max_overlap_fraction:
        description: >
          A run fails when a disk overlaps the plate by more than this fraction of its own
          radius. The contacts are soft (k_n = 1e7): a 10-deep pile landing at Γ = 3 presses
          its bottom disks 0.022 cm into the plate, so the default catches disks on their
          way through the plate, not hard landings.
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.75
      settled_energy_fraction:
        description: >
          The relaxed pile is settled when its kinetic energy per disk is below this
          fraction of <m> g <a> (lifting a mean disk by one mean radius) and no disk is
          faster than settled_speed_fraction × sqrt(g <a>); otherwise the relax job fails
          and no point is vibrated. Measured at the end of the relaxation: 1e-8 and 0.002
          for the default pile, 5e-4 and 0.2 for the quick profile's, 3 and 3 for a pile
          still falling (docs/model.md).
        type: number
        exclusiveMinimum: 0
        default: 0.01
      settled_speed_fraction:
        description: The largest speed of a settled pile, in units of sqrt(g <a>).
        type: number
        exclusiveMinimum: 0
        default: 0.5
  resources:
    type: object
    additionalProperties: false
    default: {}
    description: >
      What each job asks a scheduler for (snakemake --profile profiles/slurm); local runs
      ignore all but the cores. Runtimes are estimated from the measured engine cost.
    properties:
      particle_step_seconds:
        description: >
          Engine seconds per disk per step on one core: 800 disks ran at 1.6–3.0e4
          steps/s here (bench/results/engine.md), i.e. 4–8e-8 s; the default takes the
          slow end.
        type: number
        exclusiveMinimum: 0
        default: 8.0e-8
      runtime_factor:
        description: Safety factor on the estimated runtime.
        type: number
        minimum: 1
        default: 3
      min_runtime_minutes:
        type: integer
        minimum: 1
        default: 10
      mem_mb:
        description: Memory per job (MB); a 12800-disk run needs well under 1 GB.
        type: integer
        minimum: 100
        default: 2000
  seeds:
    description: Random seeds; each gives an independent initial pile.
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 1}
    default: [1]
  systems:
    description: >
      Named scenes; each is packed and relaxed once per seed, then vibrated at every
      (Gamma, f) pair of its sweep.
    type: object
    minProperties: 1
    # a name is a folder name (results/<name>/…): a letter, then letters, digits, _ or -
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9_-]*$", maxLength: 64}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [W, N, Gamma, f]
      properties:
        W:
          description: Plate width (cm); periodic in x unless walls is frictional.
          type: number
          exclusiveMinimum: 0
        N:
          description: Number of disks.
          type: integer
          minimum: 1
        walls:
          description: >
            Side walls. periodic: x is periodic. frictional: vertical walls at x = 0 and
            x = W with the plate's contact law, moving with the plate (lab frame: the
            walls carry the plate's vertical velocity; plate frame: they rest); x is then
            not periodic, and the fields' periodic x bins and derivatives (analysis.fields)
            wrap across the walls. Part of the relaxed pile.
          enum: [periodic, frictional]
          default: periodic
        insert_height:
          description: Height (cm) of the random insertion region above the plate.
          type: number
          exclusiveMinimum: 0
        Gamma:
          description: Dimensionless peak accelerations Γ = 4π² A f² / g to run.
          type: array
          minItems: 1
          uniqueItems: true
          items: {type: number, exclusiveMinimum: 0}
        f:
          description: Vibration frequencies (Hz) to run.
          type: array
          minItems: 1
          uniqueItems: true
          items: {type: number, exclusiveMinimum: 0}
        branches:
          description: >
            How each Γ of the sweep starts, per f. independent: from the relaxed pile (the
            paper's protocol). up: a continuation chain in increasing Γ, each point started
            from the previous point's final state (the lowest Γ from the relaxed pile).
            down: the same in decreasing Γ, the highest Γ started from the up branch's final
            state there (an experiment's ramp up, then down). up and down measure
            hysteresis; down needs up, and both need whole vibrate.periods.
          type: array
          minItems: 1
          uniqueItems: true
          items: {enum: [independent, up, down]}
          default: [independent]
  analysis:
    type: object
    additionalProperties: false
    default: {}
    properties:
      bin_width:
        description: >
          Width (cm) of the periodic x bins of the fields. The default, two mean diameters,
          puts about 20 disks of a 10-deep pile in a bin (40 bins across W = 16).
        type: number
        exclusiveMinimum: 0
        default: 0.4
      transient:
        description: >
          Start of the steady part of each run, in periods: "auto" measures it from the
          run's own data (the latest MSER truncation point of U per period, U before each
          landing, the landing phase and the V_x pattern's rms; analysis/steady.py), a
          number ≥ 0 fixes it. Every per-collision and per-snapshot observable uses only
          what follows it.
        oneOf:
          - {type: string, enum: [auto]}
          - {type: number, minimum: 0}
        default: auto
      min_steady_periods:
        description: >
          Fewest steady periods a run must keep after its transient; with fewer its
          observables are NaN with a ``steady_reason``. With transient "auto" a run needs
          twice this many periods (MSER looks for the transient in the first half only).
        type: number
        exclusiveMinimum: 0
        default: 10
      n_collisions:
        description: >
          Fewest steady landings the field correlations need; they average all steady
          landings (the source's 10 at least), else they are NaN.
        type: integer
        minimum: 1
        default: 10
      correlation_max_gamma:
        description: Field correlations are computed only for Γ at most this (the source; docs/model.md).
        type: number
        exclusiveMinimum: 0
        default: 4.0
      autocorrelation_periods:
        description: Longest lag of c(t), in periods.
        type: number
        exclusiveMinimum: 0
        default: 2
      autocorrelation_origins:
        description: >
          Time origins of the c(t) shown as ``c``: "all" steady snapshots or only the
          "strobe" ones (one phase per period); c_t.csv holds both, with and without the
          bin means removed.
        type: string
        enum: [all, strobe]
        default: all
      wave_min_amplitude:
        description: >
          Smallest crest amplitude (cm) of a static or unlocked surface pattern
          (analysis.waves.classify) called "other", not "none": above the frozen pile's
          own roughness, measured 0.132 cm on the relaxed default pile (√2 × its 0.093 cm
          rms surface; Γ = 1.5 and 4.5 read 0.084 and 0.068 cm), with the estimate's ≈ 11 %
          scatter (bench/results/waves_validation.md). A locked f/2 or f/4 line is a wave
          at any amplitude.
        type: number
        minimum: 0
        default: 0.15
      surface_quantile:
        description: >
          The surface s(x) of a bin is the height below which this fraction of the bin's
          disk area lies, each disk counted at its top (y + a): with about 20 disks per
          bin, 0.9 is about one layer below the highest top and ignores up to two disks
          thrown up (analysis.fields.surface_profile).
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.9
  figures:
    type: object
    additionalProperties: false
    default: {}
    description: >
      Which runs the paper's figures show. A key left out is taken from the sweep: the
      first system, and for each Γ below the swept Γ nearest the paper's value (repeats
      dropped). A key that is set must name swept values.
    properties:
      system:
        description: Which system the paper's figures are drawn from (null - the first).
        type: [string, "null"]
        default: null
      tube_system:
        description: >
          The narrow-tube system of the tube flight figure (null - the narrowest system
          other than `system`; no such system: the figure is skipped).
        type: [string, "null"]
        default: null
      U_t_gammas:
        description: Γ values of Fig. 1 (U(t), p(t)); each curve is offset for clarity.
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [2, 3]
      periods_shown:
        description: Periods of Fig. 1.
        type: number
        exclusiveMinimum: 0
        default: 10
      spacetime_gamma:
        description: Γ of Fig. 2, the V_x(x, t) space-time image.
        type: number
        exclusiveMinimum: 0
        default: 3
      U_a_gammas:
        description: Γ values of Fig. 3, U_a(t) with τ marked.
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [2, 3, 4]
      c_t_gammas:
        description: Γ values of the c(t) figure.
        type: array
        items: {type: number, exclusiveMinimum: 0}
        default: [2, 3, 4]
