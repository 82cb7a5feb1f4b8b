$schema: "https://json-schema.org/draft/2020-12/schema"
title: hpm-repro configuration
description: config.yaml merged with any --configfile preset overlays.
type: object
additionalProperties: false
required: [base_seed, seeds, envs, episode_length, settings, collect]

$defs:
  factor_list:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, exclusiveMinimum: 0}
  positive_int: {type: integer, minimum: 1}
  per_env_positive_int:
    type: object
    additionalProperties: false
    required: [pendulum, halfcheetah, swimmer, ant, slim_humanoid, hopper]
    properties:
      pendulum: {$ref: "#/$defs/positive_int"}
      halfcheetah: {$ref: "#/$defs/positive_int"}
      swimmer: {$ref: "#/$defs/positive_int"}
      ant: {$ref: "#/$defs/positive_int"}
      slim_humanoid: {$ref: "#/$defs/positive_int"}
      hopper: {$ref: "#/$defs/positive_int"}

properties:
  base_seed:
    description: root of every derived seed
    type: integer
    minimum: 0
  seeds:
    description: training seeds, one run per (env, method, seed)
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 0}
  envs:
    description: environments to run
    type: array
    minItems: 1
    uniqueItems: true
    items:
      enum: [pendulum, halfcheetah, swimmer, ant, slim_humanoid, hopper]
  episode_length:
    description: steps per episode, per env
    $ref: "#/$defs/per_env_positive_int"
  settings:
    type: object
    additionalProperties: false
    required: [combine, factors]
    properties:
      combine:
        description: how two-parameter envs combine one factor list into settings
        enum: [together, grid]
      factors:
        type: object
        additionalProperties: false
        required: [train, test]
        properties:
          train: {$ref: "#/$defs/factor_list"}
          test: {$ref: "#/$defs/factor_list"}
  collect:
    type: object
    additionalProperties: false
    required: [episodes_per_setting]
    properties:
      episodes_per_setting:
        type: object
        additionalProperties: false
        required: [train, test]
        properties:
          train: {$ref: "#/$defs/positive_int"}
          test: {$ref: "#/$defs/positive_int"}
