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
    description: frictionless compression from random placement to phi0 (the common start)
    properties:
      phi_start: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.3}
      phi0: {type: number, exclusiveMinimum: 0, maximum: 0.64, default: 0.5}
      strain_rate: {type: number, exclusiveMinimum: 0, maximum: 0.01, default: 1.0e-3}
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
      frames: {type: integer, minimum: 2, maximum: 100000, default: 200}
      series_per_frame: {type: integer, minimum: 1, maximum: 10000, default: 10}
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
