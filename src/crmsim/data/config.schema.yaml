$schema: "https://json-schema.org/draft/2020-12/schema"
description: crmsim study configuration (config/config.yaml)
type: object
additionalProperties: false
anyOf:
  - required: [studies]
  - required: [design]
$defs:
  rate_dps:
    type: number
    minimum: -3600
    maximum: 3600
    not: {const: 0}
  k_value:
    description: "K = omega_r2/omega_r1: a number in [-100, 100] or a fraction string 'p/q'"
    oneOf:
      - type: number
        minimum: -100
        maximum: 100
      - type: string
        pattern: "^-?[0-9]+(\\.[0-9]+)?(/[1-9][0-9]*)?$"
  trajectory:
    description: "stationary | yaw_manoeuvre | accel_decel | ballistic, or a trajectory file path ending in .yaml"
    oneOf:
      - enum: [stationary, yaw_manoeuvre, accel_decel, ballistic]
      - type: string
        pattern: "\\.ya?ml$"
  motor:
    type: object
    additionalProperties: false
    properties:
      rate_offset_dps: {type: number, minimum: -100, maximum: 100}
      ripple_dps: {type: number, minimum: 0, maximum: 100}
      ripple_hz: {type: number, minimum: 0, maximum: 10000}
      ripple_phase_deg: {type: number, minimum: -360, maximum: 360}
  encoder:
    type: object
    additionalProperties: false
    properties:
      bits: {type: integer, minimum: 0, maximum: 32}
      noise_arcsec: {type: number, minimum: 0, maximum: 36000}
  scheme:
    type: object
    additionalProperties: false
    required: [scheme]
    properties:
      scheme: {enum: [sins, srm, crm, srm_reversing, crm_reversing, custom]}
      label: {type: string}
      reverse_every: {type: integer, minimum: 1, description: modulation periods of dwell between reversals}
      reverse_platforms: {enum: [A, B, AB]}
      accel_dps2: {type: number, minimum: 0, maximum: 1000000, description: "motor angular acceleration (0: ideal steps)"}
      custom:
        type: array
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [duration_s]
          properties:
            duration_s: {type: number, exclusiveMinimum: 0}
            rate_a_dps: {type: number, minimum: -3600, maximum: 3600}
            rate_b_dps: {type: number, minimum: -3600, maximum: 3600}
      motor:
        type: object
        additionalProperties: false
        properties:
          A: {$ref: "#/$defs/motor"}
          B: {$ref: "#/$defs/motor"}
      encoder:
        type: object
        additionalProperties: false
        properties:
          A: {$ref: "#/$defs/encoder"}
          B: {$ref: "#/$defs/encoder"}
      omega_r1_dps:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/rate_dps"}
      omega_r2_dps:
        type: array
        minItems: 1
        items: {type: number, minimum: -3600, maximum: 3600}
      k:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/k_value"}
      pairs_dps:
        type: array
        minItems: 1
        items:
          type: array
          minItems: 2
          maxItems: 2
          prefixItems:
            - {$ref: "#/$defs/rate_dps"}
            - {type: number, minimum: -3600, maximum: 3600}
  study:
    type: object
    additionalProperties: false
    required: [trajectories, schemes]
    properties:
      description: {type: string}
      trajectories:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/trajectory"}
      duration_s:
        description: run length per trajectory (s)
        type: object
        additionalProperties: {type: number, exclusiveMinimum: 0, maximum: 100000}
      imu_models:
        type: array
        minItems: 1
        items: {type: string}
      draws: {type: integer, minimum: 1, maximum: 1000000, default: 1}
      schemes:
        type: array
        minItems: 1
        items: {$ref: "#/$defs/scheme"}
      timeseries:
        type: object
        additionalProperties: false
        properties:
          draws: {type: integer, minimum: 0, default: 0}
          trajectories:
            type: array
            items: {$ref: "#/$defs/trajectory"}
      rate_hz: {type: number, exclusiveMinimum: 0, maximum: 100000}
      earth: {enum: [full, simplified]}
      spin: {enum: [decoupled, strapped]}
      arms:
        description: >-
          constant errors and noise apart: for each IMU model M of the study (a model without terms) also run
          M_constants (terms bias, scale_factor, installation: every constant of the draw, no white noise or
          bias instability) and M_noise (terms noise: no constant), on the same draws (see crmsim.config.expand_arms)
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [constants, noise]}
      sequential:
        description: >-
          draws in rounds of `block`, each round only for the groups whose verdict is still undecided, up to
          `max_draws` per group (crmsim.sequential); the study's draws is then max_draws (leave draws out)
        type: object
        additionalProperties: false
        required: [block, max_draws]
        properties:
          block: {type: integer, minimum: 2, maximum: 1000000, description: draws per round (round 0 has block draws)}
          max_draws: {type: integer, minimum: 2, maximum: 1000000, description: most draws any group gets}
          growth:
            type: number
            minimum: 1
            maximum: 10
            default: 1
            description: >-
              round r holds block x growth^r draws (rounded), the last round ending at max_draws: 1 gives rounds of
              block draws; 2 doubles each round, so a budget far above the first round takes few rounds and few looks
          futility:
            type: number
            minimum: 1
            maximum: 1000
            default: 2
            description: >-
              after any round, an undecided group stops (state futile) when the draws its power calculation
              asks for exceed futility x max_draws
          measures:
            description: the measures whose verdicts decide whether a group needs more draws
            type: array
            minItems: 1
            uniqueItems: true
            items:
              enum: [horizontal_position_final, vertical_position_final_abs, roll_max_abs, pitch_max_abs,
                     yaw_max_abs, velocity_final]
            default: [horizontal_position_final]
      design:
        description: >-
          the selection settings of a design study (written by crmsim.candidates from the config's design block;
          the round decisions read them)
        type: object
        additionalProperties: false
        required: [measure, objective, delta, alpha, budget_runs, trajectories]
        properties:
          measure: {type: string}
          objective: {enum: [worst, mean]}
          delta: {type: number, exclusiveMinimum: 0}
          alpha: {type: number, exclusiveMinimum: 0, maximum: 0.5}
          budget_runs: {type: integer, minimum: 1}
          trajectories: {type: array, minItems: 1, items: {$ref: "#/$defs/trajectory"}}
      budget:
        description: error-budget roles of the study's IMU models (see crmsim.budget)
        type: object
        additionalProperties: false
        required: [total, terms]
        properties:
          total: {type: string}
          terms:
            type: object
            minProperties: 1
            additionalProperties: {type: string}
          platform: {type: string}
properties:
  seed: {type: integer, minimum: 0, default: 0, description: study seed of every IMU draw}
  rate_hz: {type: number, exclusiveMinimum: 0, maximum: 100000, default: 1000, description: IMU sample rate (Hz)}
  earth: {enum: [full, simplified], default: full}
  spin: {enum: [decoupled, strapped], default: decoupled}
  error_rate_hz: {type: number, exclusiveMinimum: 0, default: 100}
  timeseries_rate_hz: {type: number, exclusiveMinimum: 0, default: 10}
  divergence_bound_m: {type: number, exclusiveMinimum: 0, default: 1000000.0}
  chunk:
    type: object
    additionalProperties: false
    default: {}
    properties:
      run_samples: {type: number, exclusiveMinimum: 0, default: 1000000000.0}
  verdicts:
    description: how the claims are decided (crmsim.verdicts); absent keys take the documented defaults
    type: object
    additionalProperties: false
    properties:
      alpha: {type: number, exclusiveMinimum: 0, maximum: 0.5, description: "error rate of every verdict (default 0.05)"}
      procedure:
        enum: [screen, kn]
        description: >-
          how the K claims are decided: screen (sequential screening, Bonferroni over looks; the default) or kn
          (the KN indifference-zone procedure of Kim and Nelson 2001)
      n0: {type: integer, minimum: 2, maximum: 10000, description: "first-stage draws of the KN procedure (default 10)"}
      margins:
        description: "indifference margin per measure name, or 'default' (default: 5 % of the best level)"
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          minProperties: 1
          properties:
            relative: {type: number, exclusiveMinimum: 0, maximum: 1, description: fraction of the best level}
            absolute: {type: number, exclusiveMinimum: 0, description: in the measure's unit}
  report:
    type: object
    additionalProperties: false
    default: {}
    properties:
      name: {type: string, pattern: "^[A-Za-z0-9_-]+$", default: default}
      title: {type: string, default: "crmsim report"}
  imu_models:
    type: object
    minProperties: 1
    default: {ideal: {spec: ideal}}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [spec]
      properties:
        spec: {type: string}
        distribution: {enum: [fixed, normal], default: fixed}
        terms:
          description: keep only these error terms of the spec (one-term-at-a-time error budgets)
          type: array
          minItems: 1
          items: {enum: [bias, scale_factor, installation, noise]}
  design:
    description: >-
      choose the rotation scheme for one IMU, flights and motors (crmsim design, crmsim.candidates): the
      candidates within the motor limits run as the sequential study 'design' until the best one, or the set
      within delta of it, is selected with probability >= 1 - alpha, or the run budget is spent
    type: object
    additionalProperties: false
    required: [imu, trajectories, max_rate_dps, max_accel_dps2]
    properties:
      imu: {type: string, description: "a built-in IMU spec (paper_table1, bias_only) or an IMU YAML file"}
      distribution:
        enum: [fixed, normal]
        default: normal
        description: "normal: every constant of the spec drawn per axis as N(0, value^2) (a fleet of units); fixed: as given"
      trajectories:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/trajectory"}
      duration_s:
        description: run length per trajectory (s); default the trajectory's own
        type: object
        additionalProperties: {type: number, exclusiveMinimum: 0, maximum: 100000}
      max_rate_dps: {type: number, exclusiveMinimum: 0, maximum: 3600, description: "fastest rate of either platform (deg/s)"}
      max_accel_dps2: {type: number, exclusiveMinimum: 0, maximum: 1000000, description: "motor angular acceleration (deg/s^2): reversal ramps"}
      encoder_bits: {type: integer, minimum: 0, maximum: 32, default: 0, description: "encoder bits per turn of both platforms (0: perfect)"}
      measure: {type: string, default: ph_final_m, description: "the per-run statistic to minimise (its absolute value)"}
      objective:
        enum: [worst, mean]
        default: worst
        description: "over the trajectories, per paired draw: the largest error (worst) or the mean; both are reported"
      delta: {type: number, exclusiveMinimum: 0, default: 0.5, description: "indifference margin, in the measure's unit"}
      alpha: {type: number, exclusiveMinimum: 0, maximum: 0.5, default: 0.05}
      budget_runs: {type: integer, minimum: 1, maximum: 1000000, default: 100000, description: "most runs the selection may spend"}
      block: {type: integer, minimum: 2, maximum: 100000, default: 50, description: "draws of the first round"}
      growth: {type: number, minimum: 1, maximum: 10, default: 2, description: "round r holds block x growth^r draws"}
      max_draws: {type: integer, minimum: 2, maximum: 1000000, default: 2000, description: "most draws of any candidate"}
      rates_dps:
        description: "omega_r1 grid (deg/s); default a grid from 5 deg/s up to max_rate_dps"
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 3600}
      k:
        description: "K grid (numbers or fractions 'p/q'); default -5..5 with fractions"
        type: array
        minItems: 1
        items: {$ref: "#/$defs/k_value"}
      dwell:
        description: "modulation periods between reversals of the reversing candidates"
        type: array
        uniqueItems: true
        items: {type: integer, minimum: 1, maximum: 10000}
        default: [1, 2, 4]
      theory_keep: {type: number, minimum: 1, default: 3, description: "simulate only candidates whose closed form is within this factor of the best"}
      max_candidates: {type: integer, minimum: 2, maximum: 500, default: 40, description: "most candidates simulated (the best-predicted)"}
  studies:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties: {$ref: "#/$defs/study"}
