$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  Configuration of the reproduction workflow (one preset). Units are the paper's dimensionless
  units: mean diameter 1, density 1, normal stiffness k_n = 1 (time unit sqrt(m_u/k_n)).
type: object
additionalProperties: false
properties:
  preset:
    type: string
    pattern: "^[A-Za-z0-9_-]+$"
    default: default
    description: name of the preset; every output goes under results/<preset>/
  seed:
    type: integer
    minimum: 0
    default: 2024
    description: seed of the random initial placement (the whole run is repeatable from it)
  seeds:
    type: [array, "null"]
    items: {type: integer, minimum: 0}
    minItems: 1
    uniqueItems: true
    default: null
    description: >-
      independent realisations: one initial packing and every run after it per seed, under
      results/<preset>/seed<S>/, combined in results/<preset>/{analysis,tables,figures,claims};
      replaces `seed` when given (`--config 'seeds=[1,2,3]'`)
  extra_seeds:
    type: string
    enum: [full, windows]
    default: full
    description: >-
      what the realisations after the first compute: `full` every run; `windows` only what
      the zoom windows at the zoom rate need (the loading stops at p_z, no extra rates), so
      that Table 1 at p_z, event counts, undershoots and window averages are over every seed
      while the loading branches above p_z and Fig. 6's rates come from the first
  threads:
    type: integer
    minimum: 1
    maximum: 256
    default: 1
    description: threads per simulation rule
  checkpoint_every_s:
    type: number
    exclusiveMinimum: 0
    default: 300.0
    description: wall seconds between checkpoints of a DEM rule (also written on SIGTERM)
  pilot_budget_s:
    type: number
    exclusiveMinimum: 0
    default: 30.0
    description: wall seconds of each measurement of the pilot (`snakemake pilot`)
  max_job_minutes:
    type: [number, "null"]
    exclusiveMinimum: 0
    default: null
    description: >-
      the site's wall-time limit of one job (minutes); no rule asks for more, and a DEM rule
      that needs longer runs as several jobs in turn, each continuing from the last checkpoint
  particles:
    type: object
    additionalProperties: false
    default: {}
    properties:
      count: {type: integer, minimum: 2, maximum: 10000000, default: 1000}
      diameter_min: {type: number, exclusiveMinimum: 0, default: 0.5}
      diameter_max: {type: number, exclusiveMinimum: 0, default: 1.5}
  material:
    type: object
    additionalProperties: false
    default: {}
    properties:
      density: {type: number, exclusiveMinimum: 0, default: 1.0}
  contact:
    type: object
    additionalProperties: false
    default: {}
    description: linear spring-dashpot contact; see README "Deviations from the paper" for gamma_n
    properties:
      kn: {type: number, exclusiveMinimum: 0, default: 1.0}
      gamma_n: {type: number, minimum: 0, default: 0.025}
      kt: {type: number, minimum: 0, default: 0.2}
      gamma_t: {type: number, minimum: 0, default: 0.005}
  background:
    type: object
    additionalProperties: false
    default: {}
    properties:
      gamma_b: {type: number, minimum: 0, default: 0.0025}
      gamma_br: {type: number, minimum: 0, default: 0.0005}
  time_step:
    type: object
    additionalProperties: false
    default: {}
    properties:
      fraction_of_tc: {type: number, exclusiveMinimum: 0, maximum: 0.2, default: 0.02}
  mu:
    type: array
    minItems: 1
    items: {type: number, minimum: 0, maximum: 10}
    default: [0.0, 1.0e-4, 1.0e-3, 0.01, 0.1, 0.3, 0.5, 1.0]
    description: inter-particle friction coefficients (one loading branch each)
  preparation:
    type: object
    additionalProperties: false
    default: {}
    description: >-
      The common start of every loading branch: one random frictionless packing at phi0 (paper
      Sec. 3.1: all mu start "from the same initial configuration at phi0, obtained using
      mu = 0"). The accuracy study's `preparation` knob measures what each choice gives.
    properties:
      phi_start: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.3, description: "placement compress: volume fraction of the random sequential addition"}
      phi0: {type: number, exclusiveMinimum: 0, maximum: 0.64, default: 0.5, description: "the paper's phi0 = 0.50 (Sec. 3.1)"}
      strain_rate: {type: number, exclusiveMinimum: 0, maximum: 0.01, default: 1.0e-3, description: "placement compress: frictionless compression rate from phi_start to phi0"}
      placement:
        type: string
        enum: [compress, random]
        default: random
        description: >-
          random: uniform random positions directly at phi0, overlaps removed by frictionless
          energy minimisation (none above overlap_tolerance); compress: random sequential
          addition at phi_start, frictionless compression at strain_rate to phi0. Default random,
          the literal reading of the paper: particles "randomly placed ... at a low volume
          fraction (phi ~ 0.5)" (Sec. 2.1.3), a start "obtained using mu = 0" (Sec. 3.1). The
          accuracy study's preparation knob (N = 250, loading 1e-5, two seeds) puts
          random+quenched within 0.006 of Table 1 in phi(p_z) and 0.008 in phi_j for
          mu = 0/0.1/0.3/1, where compress+as_compressed is 0.012 off at mu = 1.
      kinetic:
        type: string
        enum: [as_compressed, quenched, relaxed]
        default: quenched
        description: >-
          Velocities when the frictional loading starts: quenched (exactly zero), as_compressed
          (those the preparation ends with), relaxed (frictionless at fixed volume until
          relax_until). The paper says nothing of them; default quenched: a configuration at
          rest is what "the same initial configuration" (Sec. 3.1) names, and the knob finds a
          moving start (as_compressed, relaxed) raises phi(p_z) at mu >= 0.3 by 0.01-0.02.
      relax_until:
        type: object
        additionalProperties: false
        minProperties: 1
        maxProperties: 1
        default: {ek: 1.0e-10}
        description: >-
          kinetic relaxed: stop at E_k/E_p <= ek_ep, at kinetic energy per particle <= ek (units
          k_n <d>^2), or after a duration. At phi0 = 0.5, below jamming, the cooling gas loses
          E_p faster than E_k, so ek_ep is not reached there; the default ek = 1e-10 is 2e-5 of
          the gas's energy per particle after the default compression (~5e-6), reached in
          t ~ 1800.
        properties:
          ek_ep: {type: number, exclusiveMinimum: 0}
          ek: {type: number, exclusiveMinimum: 0}
          duration: {type: number, exclusiveMinimum: 0}
      relax_max_duration: {type: number, exclusiveMinimum: 0, default: 1.0e+4, description: "kinetic relaxed: longest relaxation of an ek_ep or ek stop (recorded as not reached there)"}
      overlap_tolerance: {type: number, exclusiveMinimum: 0, maximum: 0.01, default: 1.0e-6, description: "placement random: largest overlap left, as a fraction of the contact distance"}
  loading:
    type: object
    additionalProperties: false
    default: {}
    properties:
      strain_rate: {type: number, exclusiveMinimum: 0, maximum: 0.01, default: 1.0e-5}
      phi_max: {type: number, exclusiveMinimum: 0, maximum: 0.95, default: 0.82}
      p_z: {type: number, exclusiveMinimum: 0, default: 0.022}
      series_every_strain: {type: number, exclusiveMinimum: 0, default: 1.0e-4}
      frames_every_strain: {type: number, exclusiveMinimum: 0, default: 5.0e-3}
  zoom:
    type: object
    additionalProperties: false
    default: {}
    properties:
      strain_rate: {type: number, exclusiveMinimum: 0, maximum: 0.01, default: 1.0e-6}
      dp: {type: number, exclusiveMinimum: 0, default: 0.004}
      extra_rates:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 0.01}
        default: [1.0e-4, 1.0e-5]
        description: further zoom rates for mu = 0.1 (Fig. 6)
      frames_every_strain: {type: number, exclusiveMinimum: 0, maximum: 0.01, default: 2.0e-5, description: "strain between zoom frames, the same for every mu and rate so that distances between consecutive frames compare at equal strain steps (2e-5: 155-220 frames over the default window)"}
      series_per_frame: {type: integer, minimum: 1, maximum: 10000, default: 10}
      run_in_strain: {type: number, minimum: 0, maximum: 0.05, default: 5.0e-4, description: "strain at the zoom rate before the window opens, from the loading branch up to p_z (not recorded): the window then starts in the zoom rate's own steady state, not in the relaxation from the loading rate; 0: the window starts at the loading's p_z frame. 5e-4 (10-14 % more zoom strain) is the shortest that puts E_k/E_p within 2x of its base-line by 10 % of the window for every mu > 0 (README, benchmarks/run_in.py)"}
  events:
    type: object
    additionalProperties: false
    default: {}
    description: "event detector of the zoom windows (packings.analysis.events.EventParams): a jump of E_k/E_p above its base-line starts an event and its decay belongs to it (paper Sec. 4.2)"
    properties:
      threshold: {type: number, exclusiveMinimum: 1, default: 10.0, description: "an event starts where E_k/E_p exceeds this multiple of the base-line (and the noise band)"}
      end_factor: {type: number, exclusiveMinimum: 1, default: 2.0, description: "the event ends once E_k/E_p stays below this multiple of the base-line"}
      quiet_rows: {type: integer, minimum: 1, default: 15, description: "series rows the ratio must stay below the end level for the event to end"}
      noise_sigmas: {type: number, minimum: 0, default: 5.0, description: "the start level is at least this many robust standard deviations of the quiet rows above the base-line"}
      baseline_strain: {type: number, exclusiveMinimum: 0, default: 5.0e-4, description: "width (strain) of the running median over quiet rows that is the base-line"}
      smooth_rows: {type: integer, minimum: 1, default: 11, description: "running median (rows) for the post-event minimum"}
      undershoot_depth: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.5, description: "a post-event minimum below this fraction of the pre-event base-line that climbs back is an undershoot"}
      pre_event_strain: {type: number, exclusiveMinimum: 0, default: 2.0e-4, description: "strain before an event over which its base-line is averaged (quiet rows)"}
      recovery_fraction: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.8, description: "an undershoot has recovered where the smoothed ratio is back to this fraction of the pre-event base-line"}
  topology:
    type: object
    additionalProperties: false
    default: {}
    properties:
      complex: {type: string, enum: [flag, graph], default: flag}
      distance:
        type: string
        enum: [exact, pot]
        default: exact
        description: exact = fast exact W2 with optimality certificate; pot = POT's dense solver
  accuracy:
    type: object
    additionalProperties: false
    default: {}
    description: sizes of the accuracy-cost study (target `accuracy`, not part of `all`)
    properties:
      n: {type: integer, minimum: 20, default: 250, description: particles of the dt and rate knobs}
      seed: {type: integer, minimum: 0, default: 3}
      time_step_fractions:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 0.2}
        default: [0.1, 0.05, 0.02, 0.01, 0.005]
      time_step_duration: {type: number, exclusiveMinimum: 0, default: 40.0}
      loading_rates:
        type: array
        items: {type: number, exclusiveMinimum: 0, maximum: 0.01}
        default: [1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6]
      sizes:
        type: array
        items: {type: integer, minimum: 20}
        default: [250, 500, 1000, 2000, 4096]
      seeds:
        type: array
        items: {type: integer, minimum: 0}
        default: [1, 2]
      size_rate: {type: number, exclusiveMinimum: 0, maximum: 0.01, default: 1.0e-4}
      output_strides:
        type: array
        items: {type: integer, minimum: 1}
        default: [1, 2, 4, 8]
      tolerance_rtols:
        type: array
        items: {type: number, minimum: 0}
        default: [0.0, 1.0e-4, 1.0e-3, 1.0e-2]
      tolerance_pairs: {type: integer, minimum: 1, default: 10}
      preparation_n: {type: integer, minimum: 20, default: 250, description: "particles of the preparation knob"}
      preparation_rate:
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 0.01
        default: null
        description: loading rate of the preparation knob (null, the default - the preset's loading.strain_rate)
      preparation_mu:
        type: array
        minItems: 1
        items: {type: number, minimum: 0, maximum: 10}
        default: [0.0, 0.1, 0.3, 1.0]
        description: friction coefficients of the preparation knob (Table 1 rows; the issue is at mu >= 0.3)
      preparation_seeds:
        type: array
        minItems: 1
        items: {type: integer, minimum: 0}
        default: [1, 2]
      preparations:
        type: array
        minItems: 1
        items:
          type: string
          enum: [compress+as_compressed, compress+quenched, compress+relaxed, random+as_compressed, random+quenched, random+relaxed]
        default: [compress+as_compressed, compress+quenched, compress+relaxed, random+quenched]
        description: >-
          placement+kinetic choices the preparation knob compares (preparation.placement and
          preparation.kinetic; compress+relaxed uses preparation.relax_until)
