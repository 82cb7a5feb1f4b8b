rule returns:
    """MPC episodes in every evaluation setting: one CSV row per episode."""
    input:
        model=lambda w: (
            [pipeline.run_file(artifacts.MODEL, w.env, w.method, w.seed)]
            if pipeline.learns_model(config, w.method)
            else []
        ),
    output:
        artifacts.RETURNS,
    log:
        artifacts.job_log("returns", artifacts.RUN_KEY),
    benchmark:
        artifacts.benchmark("returns", artifacts.RUN_KEY)
    threads: config["threads"]["returns"]
    resources:
        mem_mb=4000,
        runtime=12 * 60,
    params:
        spec=lambda w: pipeline.as_json(pipeline.returns_spec(config, w.env, w.method, int(w.seed))),
        model=lambda w, input: (f"--model {input.model[0]} --fingerprint {model_fingerprint(w)}" if input.model else ""),
        device=config["device"],
        # true_dynamics plans in the simulator: its jobs need no rerun when the precision changes
        precision=lambda w: config["planner"]["precision"] if pipeline.learns_model(config, w.method) else "float32",
    shell:
        "hpm returns --spec '{params.spec}' {params.model}"
        " --out {output} --threads {threads} --device {params.device} --precision {params.precision} > {log} 2>&1"


rule prediction:
    """One-step and open-loop multi-step prediction error on held-out data."""
    input:
        model=artifacts.MODEL,
        heldout=lambda w: pipeline.data_files(config, w.env, "heldout"),
        test=lambda w: pipeline.data_files(config, w.env, "test"),
    output:
        artifacts.PREDICTION,
    log:
        artifacts.job_log("prediction", artifacts.RUN_KEY),
    benchmark:
        artifacts.benchmark("prediction", artifacts.RUN_KEY)
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    params:
        horizons=" ".join(map(str, config["evaluation"]["prediction_horizons"])),
        fingerprint=model_fingerprint,
    shell:
        "hpm prediction --model {input.model} --heldout-data {input.heldout}"
        " --test-data {input.test} --horizons {params.horizons} --out {output} --fingerprint {params.fingerprint}"
        " --threads {threads} > {log} 2>&1"


rule embeddings:
    """The learned z on held-out episodes of the training and test settings."""
    input:
        model=artifacts.MODEL,
        heldout=lambda w: pipeline.data_files(config, w.env, "heldout"),
        test=lambda w: pipeline.data_files(config, w.env, "test"),
    output:
        artifacts.EMBEDDINGS,
    log:
        artifacts.job_log("embeddings", artifacts.RUN_KEY),
    benchmark:
        artifacts.benchmark("embeddings", artifacts.RUN_KEY)
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    params:
        stride=config["evaluation"]["embedding_stride"],
        fingerprint=model_fingerprint,
    shell:
        "hpm embeddings --model {input.model} --heldout-data {input.heldout}"
        " --test-data {input.test} --stride {params.stride} --out {output} --fingerprint {params.fingerprint}"
        " --threads {threads} > {log} 2>&1"


rule clustering:
    """k-means on z against the true settings (ARI, AMI, V-measure) and 2-D PCA."""
    input:
        artifacts.EMBEDDINGS,
    output:
        scores=artifacts.CLUSTERING,
        pca=artifacts.PCA,
    log:
        artifacts.job_log("clustering", artifacts.RUN_KEY),
    benchmark:
        artifacts.benchmark("clustering", artifacts.RUN_KEY)
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    params:
        seed=config["base_seed"],
    shell:
        "hpm clustering --embeddings {input} --seed {params.seed}"
        " --out {output.scores} --pca-out {output.pca} > {log} 2>&1"


rule random_returns:
    """The returns of the random-action episodes in an env's held-out and test data."""
    input:
        lambda w: pipeline.random_action_data(config, w.env),
    output:
        artifacts.RANDOM_RETURNS,
    log:
        artifacts.job_log("random_returns", "{env}"),
    benchmark:
        artifacts.benchmark("random_returns", "{env}")
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    shell:
        "hpm random-returns --data {input} --out {output} > {log} 2>&1"
