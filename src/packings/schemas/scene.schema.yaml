$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  A DEM scene: particles, initial state, contact physics and a compression protocol.
  Dimensionless units: mean diameter 1, density 1, k_n = 1.
type: object
additionalProperties: false
required: [protocol]
$defs:
  interval:
    type: object
    additionalProperties: false
    minProperties: 1
    maxProperties: 1
    properties:
      duration: {type: number, exclusiveMinimum: 0}
      strain: {type: number, exclusiveMinimum: 0}
      steps: {type: integer, minimum: 1}
properties:
  box:
    type: object
    additionalProperties: false
    properties:
      length: {type: number, exclusiveMinimum: 0}
  particles:
    type: object
    additionalProperties: false
    properties:
      count: {type: integer, minimum: 1, maximum: 100000000}
      diameter_min: {type: number, exclusiveMinimum: 0, default: 0.5}
      diameter_max: {type: number, exclusiveMinimum: 0, default: 1.5}
      seed: {type: integer, minimum: 0, default: 0}
  initial:
    type: object
    additionalProperties: false
    minProperties: 1
    properties:
      file: {type: string, description: "CSV x,y,z,d,vx,vy,vz,wx,wy,wz; path relative to the scene"}
      phi: {type: number, exclusiveMinimum: 0, maximum: 0.74, description: "random start compressed (frictionless) to this volume fraction"}
      phi_start: {type: number, exclusiveMinimum: 0, maximum: 0.35, default: 0.3}
      strain_rate: {type: number, exclusiveMinimum: 0, maximum: 0.1, default: 1.0e-3}
      relax: {type: number, minimum: 0, default: 0.0, description: "hold time after reaching phi"}
      restart: {type: string, description: "HDF5 run to continue from (path relative to the scene)"}
      frame: {type: integer, default: -1}
  material:
    type: object
    additionalProperties: false
    properties:
      density: {type: number, exclusiveMinimum: 0, default: 1.0}
  contact:
    type: object
    additionalProperties: false
    properties:
      kn: {type: number, exclusiveMinimum: 0, default: 1.0}
      gamma_n: {type: number, minimum: 0, default: 0.025}
      kt: {type: number, minimum: 0, default: 0.2}
      gamma_t: {type: number, minimum: 0, default: 0.005}
      mu: {type: number, minimum: 0, maximum: 100, default: 0.0}
  background:
    type: object
    additionalProperties: false
    properties:
      gamma_b: {type: number, minimum: 0, default: 0.0025}
      gamma_br: {type: number, minimum: 0, default: 0.0005}
  effects:
    type: object
    description: "explicit model per slot (overrides what the parameters imply)"
    additionalProperties: {type: string}
  time_step:
    type: object
    additionalProperties: false
    properties:
      fraction_of_tc: {type: number, exclusiveMinimum: 0, default: 0.02}
  neighbor:
    type: object
    additionalProperties: false
    properties:
      skin: {type: number, exclusiveMinimum: 0, default: 0.2, description: "Verlet skin, in mean diameters (0.1-0.2 measure within 3 % of each other, 0.3 ~5 % slower: docs/dem-performance.md)"}
  threads: {type: integer, minimum: 1, maximum: 1024}
  protocol:
    type: array
    minItems: 1
    items:
      type: object
      additionalProperties: false
      required: [strain_rate, until]
      properties:
        strain_rate: {type: number, minimum: -0.1, maximum: 0.1}
        until:
          type: object
          additionalProperties: false
          minProperties: 1
          maxProperties: 1
          properties:
            phi: {type: number, exclusiveMinimum: 0, maximum: 1}
            pressure: {type: number, exclusiveMinimum: 0}
            duration: {type: number, exclusiveMinimum: 0}
            steps: {type: integer, minimum: 1}
            strain: {type: number, exclusiveMinimum: 0}
  output:
    type: object
    additionalProperties: false
    properties:
      series_every: {$ref: "#/$defs/interval"}
      frames_every: {$ref: "#/$defs/interval"}
      progress_every_s: {type: number, exclusiveMinimum: 0, default: 10.0}
      checkpoint_every_s: {type: number, exclusiveMinimum: 0, default: 300.0, description: "wall seconds between checkpoints (also written on SIGTERM/SIGINT)"}
