$schema: "https://json-schema.org/draft/2020-12/schema"
title: hpm-repro configuration
description: config.yaml merged with any --configfile preset overlays.
type: object
additionalProperties: false
required: [base_seed, seeds, envs, episode_length, settings, collect, methods, method_table, model, training, threads, device, planner, evaluation]

$defs:
  factor_list:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, exclusiveMinimum: 0}
  positive_int: {type: integer, minimum: 1}
  # Filled in from hpm.catalog by hpm.config.config_schema, so that env names, method kinds and
  # their options are declared in one place:
  #   env_name              {enum: the catalog's envs}
  #   per_env_positive_int  an object with one positive integer per env
  #   method_entry          a method_table entry: kind, envs, seeds, and only the options of its kind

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
    items: {$ref: "#/$defs/env_name"}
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
        required: [train, heldout, test]
        properties:
          train: {$ref: "#/$defs/positive_int"}
          heldout: {$ref: "#/$defs/positive_int"}
          test: {$ref: "#/$defs/positive_int"}
  methods:
    description: entries of method_table to run
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string}
  method_table:
    description: method name -> kind and options; variants are entries
    type: object
    minProperties: 1
    additionalProperties: {$ref: "#/$defs/method_entry"}
  model:
    type: object
    additionalProperties: false
    required: [hidden, layers, ensemble_size, probabilistic, activation, history_length]
    properties:
      hidden: {$ref: "#/$defs/positive_int"}
      layers: {$ref: "#/$defs/positive_int"}
      ensemble_size: {$ref: "#/$defs/positive_int"}
      probabilistic: {type: boolean}
      activation: {enum: [swish, relu, tanh]}
      history_length: {$ref: "#/$defs/positive_int"}
  training:
    type: object
    additionalProperties: false
    required: [iterations, epochs, batch_size, segment_length, segments_per_trajectory, learning_rate, weight_decay,
               episodes_per_iteration]
    properties:
      segment_length: {description: "consecutive steps that share one z", $ref: "#/$defs/positive_int"}
      segments_per_trajectory: {description: "segments a minibatch draws from each trajectory it picks", $ref: "#/$defs/positive_int"}
      iterations: {$ref: "#/$defs/positive_int"}
      epochs: {$ref: "#/$defs/positive_int"}
      batch_size: {$ref: "#/$defs/positive_int"}
      learning_rate: {type: number, exclusiveMinimum: 0}
      weight_decay: {type: number, minimum: 0}
      episodes_per_iteration: {$ref: "#/$defs/positive_int"}
  threads:
    description: threads per job of the train and returns rules
    type: object
    additionalProperties: false
    required: [train, returns]
    properties:
      train: {$ref: "#/$defs/positive_int"}
      returns: {$ref: "#/$defs/positive_int"}
  device:
    description: where the train and returns jobs compute; auto is CUDA when torch sees a GPU, else the CPU
    enum: [auto, cpu, cuda]
  planner:
    type: object
    additionalProperties: false
    required: [kind, horizon, population, elites, iterations, alpha, init_var, noise_beta, population_decay,
               keep_elites, bounds, execute, particles, rows_per_pass, precision]
    properties:
      kind: {description: "cem or icem (the values: hpm.specs.PLANNER_KINDS, filled in by hpm.config)"}
      horizon: {$ref: "#/$defs/positive_int"}
      population: {$ref: "#/$defs/positive_int"}
      elites: {$ref: "#/$defs/positive_int"}
      iterations: {$ref: "#/$defs/positive_int"}
      alpha: {type: number, minimum: 0, exclusiveMaximum: 1}
      init_var: {type: number, exclusiveMinimum: 0}
      noise_beta: {description: "icem: exponent of the noise's power spectrum (0: white noise)", type: number, minimum: 0}
      population_decay: {description: "icem: the population shrinks by this factor per iteration", type: number,
                         minimum: 1}
      keep_elites: {description: "icem: fraction of the elites kept", type: number, minimum: 0, maximum: 1}
      bounds: {description: "icem: cap or clip (the values: hpm.specs.ICEM_BOUNDS, filled in by hpm.config)"}
      execute: {description: "icem: best or mean (the values: hpm.specs.ICEM_EXECUTE, filled in by hpm.config)"}
      particles: {$ref: "#/$defs/positive_int"}
      rows_per_pass:
        description: bound on the rows of one model forward pass (envs are grouped); 0 for no bound
        type: integer
        minimum: 0
      precision:
        description: the planner model's number format; auto is bfloat16 where the device computes it natively
        enum: [auto, float32, bfloat16]
      by_env:
        description: per env, planner keys that replace the ones above for that env's runs (not precision)
        # filled in by hpm.config.config_schema: one object per env of the catalog, each with the
        # planner's properties but precision and by_env
  evaluation:
    type: object
    additionalProperties: false
    required: [episodes_per_setting, return_splits, prediction_horizons, embedding_stride]
    properties:
      episodes_per_setting: {$ref: "#/$defs/positive_int"}
      return_splits:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [heldout, test]}  # fresh episodes in the training settings, and the test settings
      prediction_horizons:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/$defs/positive_int"}
      embedding_stride: {description: "steps between the held-out steps whose z is clustered", $ref: "#/$defs/positive_int"}
