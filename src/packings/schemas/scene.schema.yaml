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
      phi: {type: number, exclusiveMinimum: 0, maximum: 0.74, description: "volume fraction of a random start, prepared frictionless (see placement, kinetic)"}
      phi_start: {type: number, exclusiveMinimum: 0, maximum: 0.35, default: 0.3}
      strain_rate: {type: number, exclusiveMinimum: 0, maximum: 0.1, default: 1.0e-3}
      relax: {type: number, minimum: 0, default: 0.0, description: "hold time after reaching phi"}
      placement:
        type: string
        enum: [compress, random]
        description: >-
          How a random start (initial.phi) places its particles. compress (default): random
          sequential addition without overlap at phi_start, then frictionless compression at
          strain_rate to phi. random: uniform random positions directly at phi, overlaps then
          removed by minimising the harmonic overlap energy at fixed box (FIRE) until none
          exceeds overlap_tolerance; zero velocities; phi_start and strain_rate unused. The paper
          (Sec. 2.1.3): particles "are randomly placed ... at a low volume fraction (phi ~ 0.5)",
          then compressed; Sec. 3.1: every mu starts "from the same initial configuration at
          phi0, obtained using mu = 0". Both choices fit these words; compress is the default
          because random sequential addition cannot reach phi ~ 0.5 by itself (it stops near
          0.38) and an obtained configuration suggests a frictionless process.
      kinetic:
        type: string
        enum: [as_compressed, quenched, relaxed]
        description: >-
          The kinetic state of the prepared packing, with which the frictional loading starts.
          as_compressed (default): the velocities the preparation ends with (after relax).
          quenched: velocities and spins set to exactly 0. relaxed: frictionless run at fixed
          volume until relax_until. The paper says nothing of the velocities at phi0; the
          default keeps the state of the mu = 0 process that obtained the configuration.
      relax_until:
        type: object
        additionalProperties: false
        minProperties: 1
        maxProperties: 1
        description: >-
          Stop of kinetic: relaxed, checked every 20 steps. ek_ep: E_k/E_p <= value (E_p = 0
          counts as reached only with E_k = 0 too; below jamming a cooling gas has E_p -> 0
          faster than E_k, so this stop suits a start above jamming). ek: kinetic energy per
          particle <= value (units k_n <d>^2; suits a gas below jamming). duration: for this
          time. A stop not reached by relax_max_duration ends there, recorded as not reached
          in the run file's preparation attribute.
        properties:
          ek_ep: {type: number, exclusiveMinimum: 0}
          ek: {type: number, exclusiveMinimum: 0}
          duration: {type: number, exclusiveMinimum: 0}
      relax_max_duration:
        type: number
        exclusiveMinimum: 0
        description: "longest relaxation of relax_until ek_ep or ek (default 1e4 time units)"
      overlap_tolerance:
        type: number
        exclusiveMinimum: 0
        maximum: 0.01
        description: >-
          placement: random stops removing overlaps when none exceeds this fraction of its
          contact distance (default 1e-6; the minimisation aims at gaps of that size, so most
          packings end with no contact at all)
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
        record: {type: boolean, default: true, description: "false: the stage writes no series rows and no frames (a run-in before the recorded part of a run); the next recorded stage starts with a row and a frame of the state it starts from"}
        end_on_frame: {type: boolean, default: false, description: "after the stop, go on at this rate to the next frame of output.frames_every, so that the last frame interval equals the others"}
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
