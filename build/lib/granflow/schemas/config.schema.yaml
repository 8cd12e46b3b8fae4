$schema: "https://json-schema.org/draft/2020-12/schema"
description: granflow sweep configuration (docs/reference/config.md, generated from this file by `granflow manual config`, documents every key)
type: object
additionalProperties: false
required: [fidelity, grid, box, timing, rows]
# A key marked `result: false` changes no run's result (how a run is logged, checked or
# spread over ranks, a name): the simulate and reduce rules' recorded params leave it out
# (granflow.core.schema.result_part), so editing it reruns nothing. Every other key counts.
# Ids name directories: their patterns refuse '.', '..' and '/' (tests walk every id).
# Every integer has a range (minimum and maximum) and every list a length range (minItems
# and maxItems): a value no run can use (a seed of 20 digits) is refused here, naming it
# (tests/test_schema_bounds.py walks them and names its exceptions). The anchors name the
# shared limits: a seed below 2^31 (a C int), at most 1000 seeds, at most 100 values in a
# list of angles, Gammas, N, time steps or widths, N at most 10^7.
properties:
  fidelity:
    description: preset of numerical knobs, config/presets/<fidelity>.yaml
    enum: [smoke, quick, paper, quick-base20x20, hstop-base20x100, quick-window3x, quick-dt-half, quick-average2x, quick-bed-volume]
  seed:
    description: "one realization: the random seed of the bed and the initial pack; given without seeds, the run's only seed"
    type: integer
    minimum: 1
    maximum: &seed_max 2147483647
    default: 1
  seeds:
    description: "realizations: every scene and h_stop chain runs once per seed (its own bed and pack); left out, the preset's (quick: [1, 2, 3]), or [seed] where seed is given"
    type: array
    minItems: 1
    maxItems: &seeds_max 1000
    uniqueItems: true
    items: {type: integer, minimum: 1, maximum: *seed_max}
  study:
    description: "name of the study: 'reproduction' writes results/ and logs/, any other name results/study~NAME/ and logs/study~NAME/"
    type: string
    pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]*$"
    default: reproduction
  material:
    description: "bead and bed material (Section 2.1, Table 1 of the paper)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      d: {type: number, exclusiveMinimum: 0, default: 0.006, description: bead diameter (m)}
      density: {type: number, exclusiveMinimum: 0, default: 2500.0, description: "bead (and bed) density (kg/m^3)"}
      youngs_modulus: {type: number, minimum: 5.0e+6, default: 5.0e+6, description: "Young's modulus E (Pa); at least 5e6, LIGGGHTS' SI limit"}
      poisson_ratio: {type: number, exclusiveMinimum: -1, exclusiveMaximum: 0.5, default: 0.45, description: "Poisson ratio nu"}
      restitution: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.6, description: "restitution coefficient e"}
      friction_pp: {type: number, minimum: 0, default: 0.5, description: "sliding friction bead/bead"}
      friction_pw: {type: number, minimum: 0, default: 0.5, description: "sliding friction bead/bed and bead/floor"}
      rolling_friction: {type: number, minimum: 0, default: 0.02, description: "rolling friction mu_r (cdt); 0 turns the model off"}
      torsion_torque: {type: boolean, default: false, description: "rolling_friction cdt's torsionTorque (LIGGGHTS default off; the paper's Appendix A has no torsional torque)"}
  bed:
    description: "the rough bed of fixed spheres (granflow.model.bed)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      coverage: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.45, description: "projected area fraction of the bed spheres"}
      coverage_reading: {type: string, enum: [area, volume], description: "bed.coverage as the projected area fraction of the discs (area, random sequential adsorption; what an absent key means, so the default config and its runs' parameters stay as they were) or as the volume fraction of the layer lambda thick (volume: area fraction 3/2 of it, spheres settled onto the plane); granflow.model.bed"}
  vibration:
    description: "the bed's vibration (Gamma = A (2 pi f)^2 / g per scene)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      frequency: {type: number, exclusiveMinimum: 0, default: 40.816326530612244, description: Hz}
      floor: {type: string, enum: [moving, still], default: moving, description: "the flat floor under the bed spheres moves with them (the paper's vibrated xy-plane) or stands still"}
  box:
    description: "the base of every scene (in d); rows of boxes override it"
    type: object
    additionalProperties: false
    required: [lx_over_d, ly_over_d]
    properties:
      lx_over_d: {type: number, exclusiveMinimum: 0, description: "base length along the flow x (d), at least 2 lambda/d"}
      ly_over_d: {type: number, exclusiveMinimum: 0, description: "base width along the vibration y (d), at least 2 lambda/d"}
  boxes:
    description: per-row base overriding box (e.g. a long ly for the transverse waves of Fig. 13)
    type: object
    default: {}
    additionalProperties:
      type: object
      additionalProperties: false
      properties:
        lx_over_d: {type: number, exclusiveMinimum: 0, description: "that row's base length along x (d)"}
        ly_over_d: {type: number, exclusiveMinimum: 0, description: "that row's base width along y (d)"}
  timing:
    description: "time step and the protocol's durations"
    type: object
    additionalProperties: false
    required: [dt]
    properties:
      dt: {type: number, exclusiveMinimum: 0, description: "requested time step (s); lowered so that the vibration period is a whole multiple of samples_per_period steps"}
      settle_time: {type: number, minimum: 0, default: 0.5, description: "settling with gravity normal to the bed (s)"}
      tilt_time: {type: number, minimum: 0, default: 0.2, description: "linear tilt of gravity from 0 to theta (s)"}
      segment_time: {type: number, exclusiveMinimum: 0, default: 0.49, description: "length of one segment (s, rounded up to whole periods); the steady test runs after each"}
      max_time: {type: number, minimum: 0, default: 6.0, description: "flow time after tilting at which an unsteady run gives up (s; steady = false)"}
      average_time: {type: number, minimum: 0, default: 1.0, description: "averaging window once steady (s)"}
      samples_per_period: {type: integer, minimum: 1, maximum: 10000000, default: 4, description: "atom dumps per vibration period (paper: 4, T/4)"}
      contact_samples_per_period: {type: integer, minimum: 1, maximum: 10000000, default: 1, description: "contact dumps per period (stress)"}
      thermo_every: {type: integer, minimum: 1, maximum: 1000000000, default: 1000, result: false, description: steps between two thermo lines of the log}
      max_dt_rayleigh_fraction: {type: number, exclusiveMinimum: 0, default: 0.3, description: "largest dt / Rayleigh time accepted"}
      max_dt_collision_fraction: {type: number, exclusiveMinimum: 0, default: 0.2, description: "largest dt / Hertz contact time at impact_speed accepted"}
      impact_speed: {type: number, exclusiveMinimum: 0, default: 1.0, description: "impact speed of the contact-time check (m/s)"}
      allow_unstable_dt: {type: boolean, default: false, description: "accept a dt above those limits (at your risk)"}
      launch_theta: {type: number, minimum: 0, exclusiveMaximum: 90, default: 0.0, description: "deg; gravity scenes and h_stop probes first flow at this steeper angle (0: off)"}
      launch_time: {type: number, minimum: 0, default: 0.5, description: s held at launch_theta}
  limits:
    description: what a config may ask of the disk (granflow.model.config.check_consistency)
    type: object
    result: false
    additionalProperties: false
    default: {}
    properties:
      max_dump_gb: {type: number, exclusiveMinimum: 0, default: 100, description: "largest predicted dump (atom and contact dumps) of one scene (GB); a config predicting more is refused"}
      max_steps: {type: number, exclusiveMinimum: 0, default: 1.0e+8, description: "most time steps of one scene (settle to the end of averaging); a config predicting more is refused"}
  steady:
    description: steady-state test (granflow.run.steady), Section 2.2 of the paper
    type: object
    additionalProperties: false
    default: {}
    properties:
      window: {type: number, exclusiveMinimum: 0, default: 0.5, description: "length of the two compared windows of the steady test (s)"}
      drift_tolerance: {type: number, exclusiveMinimum: 0, default: 0.02, description: "allowed relative change of the surface velocity"}
      uniformity_tolerance: {type: number, exclusiveMinimum: 0, default: 0.05, description: "allowed relative spread of the x-slab velocities"}
      v_floor_over_sqrt_gd: {type: number, exclusiveMinimum: 0, default: 0.01, description: "speed (sqrt(gd)) below which a pile counts as arrested"}
      min_flow_time: {type: number, minimum: 0, default: 0.0, description: "earliest flow time at which a run may be called steady (s)"}
  hstop:
    description: h_stop chains (Section 3.1), granflow.run.hstop_chain (protocol step_down, on the chain machine granflow.run.chain) or granflow.run.hstop (bisection)
    type: object
    additionalProperties: false
    default: {}
    properties:
      grid:
        description: cases, one entry per (lambda, list of theta, list of gamma)
        type: array
        minItems: 0
        maxItems: 1000
        default: []
        items:
          type: object
          additionalProperties: false
          required: [id, lambda_over_d, theta, gamma]
          properties:
            id: {type: string, pattern: "^[A-Za-z0-9_]+$", result: false, description: "case name"}
            lambda_over_d: {type: number, minimum: 1, description: "bed sphere diameter / d: bed spheres are not smaller than a bead"}
            theta: {type: array, items: {type: number, minimum: 0, exclusiveMaximum: 90}, minItems: 1, maxItems: 100, description: "tilts of the case (deg)"}
            gamma: {type: array, items: {type: number, minimum: 0}, minItems: 1, maxItems: 100, description: "Gamma values of the case"}
      rows:
        description: "which hstop.grid entries run: all, or a mapping id -> subsets of theta and gamma"
        default: all
        oneOf:
          - const: all
          - type: object
            additionalProperties:
              type: object
              additionalProperties: false
              properties:
                theta: {type: array, items: {type: number}, minItems: 1, maxItems: 100, description: "the tilts of that hstop.grid entry that run"}
                gamma: {type: array, items: {type: number}, minItems: 1, maxItems: 100, description: "the Gamma values of that hstop.grid entry that run"}
      h_max_over_d: {type: number, exclusiveMinimum: 0, default: 30, description: starting (flowing) height h/d}
      h_min_over_d: {type: number, exclusiveMinimum: 0, default: 1.5, description: smallest probed h/d above the layer that fills the bed gaps}
      tolerance_over_d: {type: number, exclusiveMinimum: 0, default: 0.5, description: bracket half width in h/d}
      max_probes: {type: integer, minimum: 2, maximum: 100, default: 10, description: "most probes of a chain"}
      probe_time: {type: number, exclusiveMinimum: 0, default: 3.0, description: "s of flow per probe at most (a probe undecided there is reported undecided)"}
      window: {type: number, exclusiveMinimum: 0, default: 0.5, description: "the probe's two compared windows (s)"}
      threshold: {type: number, exclusiveMinimum: 0, default: 0.01, description: arrest below this mean v_x / sqrt(gd)}
      protocol: {enum: [step_down, bisection], default: step_down, description: "step_down: the paper's protocol (granflow.run.chain.StepPlan): enter flowing at theta, cut the layer by step_over_d until it arrests, flowing only after observation_time; bisection: the earlier bisection on N from a pile launched at timing.launch_theta, with the mean-v_x verdict (kept to measure the two against each other)"}
      observation_time: {type: number, exclusiveMinimum: 0, maximum: 600, default: 4.9, description: "T_obs (s): a step_down probe is called flowing only after flowing this long (arrests are called as soon as a window shows them); at most 600 s"}
      step_over_d: {type: number, exclusiveMinimum: 0, maximum: 5, default: 0.5, description: "step_down: the height Δh (d) cut from a flowing layer at each step near h_stop; at most 5 d"}
      coarse_fraction: {type: number, minimum: 0, maximum: 0.5, default: 0.25, description: "step_down: the share of a flowing layer cut while no arrest lies below it (0: steps of step_over_d from the entry on); at most 0.5"}
      entry_margin_over_d: {type: number, minimum: 0, maximum: 20, default: 1.0, description: "step_down: the entry pile's height above a finished neighbour's h_stop (d)"}
      mobile_over_d: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.1, description: "step_down: a bead that moved more than this (d) over one segment counts as mobile; at most 1 d"}
      mobile_fraction: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.05, description: "step_down: a layer with fewer mobile beads than this fraction over one segment is arrested (only a few beads at the free surface rearrange); at most 0.5"}
      neighbours: {type: boolean, default: false, description: "guess from finished chains of the same bed and warm-start from their flowing probes at the same theta (measured: 0.55 of the bead-seconds, but the verdicts depend on the state a probe is thinned from, docs/explanation/speed.md); false: the plain bisection, every chain on its own"}
  analysis:
    description: fits and figures (granflow.analysis.sweep_fits)
    type: object
    additionalProperties: false
    default: {}
    properties:
      include_unsteady: {type: boolean, default: false, description: fit scenes that never reached steady state too (flagged)}
  profiles:
    description: "the depth profiles of a scene (granflow.reduce.profiles)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      bin_width_over_d: {type: number, minimum: 0.01, default: 0.5, description: "depth bin width (d); at least d/100 (finer bins hold no bead and cost memory)"}
  parallel:
    description: how a run is spread over MPI ranks (changes no result beyond round-off)
    type: object
    result: false
    additionalProperties: false
    default: {}
    properties:
      beads_per_rank: {type: integer, minimum: 1, maximum: 10000000, default: 3000, description: "one MPI rank per this many beads"}
      max_ranks: {type: integer, minimum: 1, maximum: 4096, default: 2, description: "most ranks for one scene (never more than --cores)"}
      neighbor_skin_over_d: {type: number, exclusiveMinimum: 0, maximum: 5, default: 0.5, description: "LIGGGHTS neighbor skin (d); at most 5 d (neighbor lists grow with its cube)"}
  convergence:
    description: the convergence study (snakemake convergence), granflow.studies.convergence; one knob at a time on a small base
    type: object
    additionalProperties: false
    default: {}
    properties:
      base_over_d: {type: number, exclusiveMinimum: 0, default: 8, description: side of the square base of the dt runs (d)}
      bases_over_d: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1, maxItems: &values_max 100, default: [6, 8, 12], description: bases of the base-area runs (d)}
      h_over_d: {type: number, exclusiveMinimum: 0, default: 12, description: pile height of the flow runs (d)}
      lambda_over_d: {type: number, minimum: 1, default: 3, description: "bed spheres are not smaller than a bead"}
      gravity:
        description: "the gravity-driven scene of the study"
        type: object
        additionalProperties: false
        default: {theta: 24, gamma: 0}
        properties: {theta: {type: number, minimum: 0, exclusiveMaximum: 90, description: "its tilt (deg)"}, gamma: {type: number, minimum: 0, description: its Gamma}}
      vibration:
        description: "the vibration-driven scene of the study"
        type: object
        additionalProperties: false
        default: {theta: 20, gamma: 4.26}
        properties: {theta: {type: number, minimum: 0, exclusiveMaximum: 90, description: "its tilt (deg)"}, gamma: {type: number, minimum: 0, description: its Gamma}}
      timing:
        description: "the same fixed protocol for every variant (not a steady-state test)"
        type: object
        additionalProperties: false
        default: {settle_time: 0.3, tilt_time: 0.1, segment_time: 0.245, transient_time: 0.98, average_time: 0.98}
        properties:
          settle_time: {type: number, minimum: 0, description: "settling (s)"}
          tilt_time: {type: number, minimum: 0, description: "tilt (s)"}
          segment_time: {type: number, exclusiveMinimum: 0, description: "segment length (s)"}
          transient_time: {type: number, minimum: 0, description: flow before averaging (s), the same for every variant}
          average_time: {type: number, exclusiveMinimum: 0, description: "averaging window (s)"}
      dt: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1, maxItems: *values_max, default: [2.0e-4, 1.0e-4, 5.0e-5, 2.0e-5], description: time steps of the full flow runs (s)}
      dt_default: {type: number, exclusiveMinimum: 0, default: 1.0e-4, description: dt of the base-area, window and bin variants (s)}
      short_dt: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 0, maxItems: *values_max, default: [1.0e-6, 1.0e-5, 1.0e-4], description: time steps of the short runs from the default gravity run's restart (s)}
      short_time: {type: number, exclusiveMinimum: 0, default: 0.098, description: segment of a short run (s); one transient and one averaged}
      hstop_dt: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 0, maxItems: *values_max, default: [1.0e-4, 5.0e-5, 2.0e-5], description: time steps of the h_stop bisections (s)}
      hstop:
        description: "the h_stop bisection of the study (as the hstop keys)"
        type: object
        additionalProperties: false
        default: {theta: 28, gamma: 0, h_max_over_d: 8, h_min_over_d: 1.5, tolerance_over_d: 1.0, max_probes: 4, probe_time: 0.98, window: 0.245}
        properties:
          theta: {type: number, minimum: 0, exclusiveMaximum: 90, description: "tilt (deg)"}
          gamma: {type: number, minimum: 0, description: "Gamma"}
          h_max_over_d: {type: number, exclusiveMinimum: 0, description: "starting height h/d"}
          h_min_over_d: {type: number, exclusiveMinimum: 0, description: "smallest probed height h/d"}
          tolerance_over_d: {type: number, exclusiveMinimum: 0, description: "bracket half width h/d"}
          max_probes: {type: integer, minimum: 2, maximum: 100, description: "most probes"}
          probe_time: {type: number, exclusiveMinimum: 0, description: "flow per probe at most (s)"}
          window: {type: number, exclusiveMinimum: 0, description: "compared windows (s)"}
      average_times: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 0, maxItems: *values_max, default: [0.245, 0.49, 0.98], description: averaging windows taken from the default run (s)}
      bin_width_over_d: {type: number, minimum: 0.01, default: 0.5, description: bin width of every run but the bin variants (d)}
      bins_over_d: {type: array, items: {type: number, minimum: 0.01}, minItems: 0, maxItems: *values_max, default: [0.25, 0.5, 1.0], description: bin widths applied to the default run (d)}
      restitution_dt: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 0, maxItems: *values_max, default: [1.0e-6, 1.0e-5, 2.0e-5, 5.0e-5, 1.0e-4, 2.0e-4], description: time steps of the collision runs (s)}
      impact_speed: {type: number, exclusiveMinimum: 0, default: 0.5, description: relative normal speed of the collision runs (m/s)}
  ablation:
    description: "the ablation (snakemake ablation), granflow.studies.ablation: which set-up knob moves which law; each variant re-runs the ablation rows (and, with parts [flowrule], the Gamma = 0 h_stop chains) with its knobs changed"
    type: object
    additionalProperties: false
    default: {}
    properties:
      rows:
        description: "the grid rows (and N, gamma subsets) every variant runs, as config key rows"
        type: object
        default: {v20: {N: [62500], gamma: [2.13, 4.26, 6.40]}}
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            N: {type: array, items: {type: integer, minimum: 1, maximum: &n_max 10000000}, minItems: 1, maxItems: *values_max, description: "the N of that row that run"}
            gamma: {type: array, items: {type: number, minimum: 0}, minItems: 1, maxItems: *values_max, description: "the Gamma values of that row that run"}
      gravity_rows:
        description: "the grid rows a variant with parts [gravity] runs (Eqs. 2, 5, 6)"
        type: object
        default: {g24a: {}, g28a: {}}
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            N: {type: array, items: {type: integer, minimum: 1, maximum: *n_max}, minItems: 1, maxItems: *values_max, description: "the N of that row that run"}
            gamma: {type: array, items: {type: number, minimum: 0}, minItems: 1, maxItems: *values_max, description: "the Gamma values of that row that run"}
      flowrule:
        description: "the Gamma = 0 h_stop chains of a variant with parts [flowrule]"
        type: object
        additionalProperties: false
        default: {row: flowrule, theta: [21, 22, 23, 24, 25, 26, 28]}
        properties:
          row: {type: string, description: the hstop.grid row of the chains}
          theta: {type: array, items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}, minItems: 0, maxItems: *values_max, description: "their tilts (deg)"}
      variants:
        description: "the variants besides default, each with the knobs it changes; parts is [vibration] (default) and/or flowrule, gravity"
        type: array
        minItems: 0
        maxItems: 100
        default:
          - {id: floor_still, floor: still}
          - {id: torsion_on, torsion_torque: true, parts: [vibration, flowrule, gravity]}
          - {id: floor_still_torsion_on, floor: still, torsion_torque: true}
          - {id: dt_5e-5, dt: 5.0e-5}
          - {id: coverage_0.35, coverage: 0.35, parts: [flowrule]}
          - {id: coverage_0.5, coverage: 0.5, parts: [flowrule]}
        items:
          type: object
          additionalProperties: false
          required: [id]
          properties:
            id: {type: string, pattern: "^[A-Za-z0-9_][A-Za-z0-9_.-]*$", description: "a directory under results/ablation: no '/', not '.' or '..'"}
            floor: {type: string, enum: [moving, still], description: "the floor under the bed spheres"}
            torsion_torque: {type: boolean, description: "LIGGGHTS' torsionTorque"}
            dt: {type: number, exclusiveMinimum: 0, description: "time step (s)"}
            coverage: {type: number, exclusiveMinimum: 0, maximum: 0.5, description: "bed coverage"}
            parts: {type: array, items: {type: string, enum: [vibration, flowrule, gravity]}, minItems: 1, maxItems: 3, description: "which rows the variant reruns"}
  ladder:
    description: the fidelity ladder (snakemake ladder), granflow.studies.ladder; each rung is a preset run as its own study
    type: object
    additionalProperties: false
    default: {}
    properties:
      rungs:
        description: "the rungs (presets) the ladder runs, each with its own seeds (granflow.studies.ladder.RUNGS); default every rung"
        type: array
        minItems: 1
        maxItems: 7
        uniqueItems: true
        items: {type: string, enum: &rung_names [quick, quick-base20x20, hstop-base20x100, quick-window3x, quick-dt-half, quick-average2x, quick-bed-volume]}
        default: [quick, quick-base20x20, hstop-base20x100, quick-window3x, quick-dt-half, quick-average2x, quick-bed-volume]
      seeds:
        description: "the bed seeds every selected rung runs with, instead of each rung's own (granflow.studies.ladder.RUNGS)"
        type: array
        minItems: 1
        maxItems: *seeds_max
        uniqueItems: true
        items: {type: integer, minimum: 1, maximum: *seed_max}
      rung_seeds:
        description: "the bed seeds of the rungs named here, instead of ladder.seeds or their own"
        type: object
        propertyNames: {enum: *rung_names}
        additionalProperties:
          type: array
          minItems: 1
          maxItems: *seeds_max
          uniqueItems: true
          items: {type: integer, minimum: 1, maximum: *seed_max}
  rows:
    description: "which grid rows run: all, or a mapping row id -> subsets of N and gamma"
    oneOf:
      - const: all
      - type: object
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            N: {type: array, items: {type: integer, minimum: 1, maximum: *n_max}, minItems: 1, maxItems: *values_max, description: "the N of that grid row that run (the paper's counts)"}
            gamma: {type: array, items: {type: number, minimum: 0}, minItems: 1, maxItems: *values_max, description: "the Gamma values of that grid row that run"}
  grid:
    description: "the design, one entry per row (Table 2 of the paper in config/config.yaml)"
    type: array
    minItems: 1
    maxItems: 1000
    items:
      type: object
      additionalProperties: false
      required: [id, regime, lambda_over_d, theta, N, gamma]
      properties:
        id: {type: string, pattern: "^[A-Za-z0-9_]+$", result: false, description: "row name, unique"}
        regime: {enum: [gravity, vibration], description: "theta above (gravity) or below (vibration) theta_c"}
        lambda_over_d: {type: number, minimum: 1, description: "bed sphere diameter / d: bed spheres are not smaller than a bead"}
        theta: {type: number, minimum: 0, exclusiveMaximum: 90, description: tilt (deg)}
        N: {type: array, items: {type: integer, minimum: 1, maximum: *n_max}, minItems: 1, maxItems: *values_max, description: "particle counts on the paper's 20d x 100d base, scaled to the preset's base at the same h/d"}
        gamma: {type: array, items: {type: number, minimum: 0}, minItems: 1, maxItems: *values_max, description: "Gamma = A (2 pi f)^2 / g"}
  phase:
    description: "the flow/no-flow diagram in (theta, Gamma), Fig. 1 measured (granflow.run.phase; target `snakemake phase`)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      theta_c: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90, default: 20.92, description: "critical angle (deg) of the diagram's piles without vibration; every searched angle lies below it (default: the paper's theta_1)"}
      h_over_d:
        description: "pile heights h/d, each inside [hstop.h_min_over_d, hstop.h_max_over_d]"
        type: array
        items: {type: number, exclusiveMinimum: 0}
        minItems: 1
        maxItems: *values_max
        default: [10]
      protocols:
        description: "angles (deg) searched from rest (Gamma raised on a settled pile: Gamma_start) and from flow (Gamma lowered on a flowing pile: Gamma_stop)"
        type: object
        additionalProperties: false
        default: {}
        properties:
          rest: {type: array, items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}, minItems: 0, maxItems: *values_max, default: [], description: "angles (deg) searched from rest"}
          flow: {type: array, items: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 90}, minItems: 0, maxItems: *values_max, default: [], description: "angles (deg) searched from flow"}
      gamma_min: {type: number, exclusiveMinimum: 0, default: 0.05, description: "smallest Gamma probed (flowing there: Gamma_a < gamma_min)"}
      gamma_max: {type: number, exclusiveMinimum: 0, default: 6.4, description: "largest Gamma probed, and the flowing start of the flow protocol"}
      tolerance: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.25, description: "converged when the bracket's width is at most this fraction of its midpoint"}
      max_probes: {type: integer, minimum: 2, maximum: 100, default: 8, description: probes per chain at most}
      seeds: {type: array, items: {type: integer, minimum: 1, maximum: *seed_max}, minItems: 1, maxItems: *seeds_max, default: [1, 2], description: "bed realizations: every chain runs once per seed"}
      lambda_over_d: {type: number, minimum: 1, default: 3, description: "bed sphere diameter / d of the diagram's bed"}
