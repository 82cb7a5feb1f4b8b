rule returns:
    """MPC episodes in every evaluation setting: one CSV row per episode."""
    input:
        model=lambda w: (
            [f"{pipeline.run_dir(w.env, w.method, w.seed)}/model.pt"]
            if pipeline.learns_model(config, w.method)
            else []
        ),
    output:
        "results/eval/{env}/{method}/seed{seed}/returns.csv",
    params:
        spec=lambda w: pipeline.as_json(pipeline.returns_spec(config, w.env, w.method, int(w.seed))),
        model=lambda w, input: (
            f"--model {input.model[0]} --fingerprint {model_fingerprint(w)}"
            if input.model
            else ""
        ),
        device=config["device"],
        # true_dynamics plans in the simulator: its jobs need no rerun when the precision changes
        precision=lambda w: config["planner"]["precision"] if pipeline.learns_model(config, w.method) else "float32",
    log:
        "results/logs/returns/{env}/{method}/seed{seed}.log",
    benchmark:
        "results/benchmarks/returns/{env}/{method}/seed{seed}.tsv"
    threads: config["threads"]["returns"]
    resources:
        mem_mb=4000,
        runtime=12 * 60,
    shell:
        "{PYTHON} -m hpm returns --spec '{params.spec}' {params.model}"
        " --out {output} --threads {threads} --device {params.device} --precision {params.precision} > {log} 2>&1"


rule prediction:
    """One-step and open-loop multi-step prediction error on held-out data."""
    input:
        model="results/runs/{env}/{method}/seed{seed}/model.pt",
        heldout=lambda w: pipeline.data_files(config, w.env, "heldout"),
        test=lambda w: pipeline.data_files(config, w.env, "test"),
    output:
        "results/eval/{env}/{method}/seed{seed}/prediction.csv",
    params:
        horizons=" ".join(map(str, config["evaluation"]["prediction_horizons"])),
        fingerprint=model_fingerprint,
    log:
        "results/logs/prediction/{env}/{method}/seed{seed}.log",
    benchmark:
        "results/benchmarks/prediction/{env}/{method}/seed{seed}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    shell:
        "{PYTHON} -m hpm prediction --model {input.model} --train-data {input.heldout}"
        " --test-data {input.test} --horizons {params.horizons} --out {output} --fingerprint {params.fingerprint}"
        " --threads {threads} > {log} 2>&1"


rule embeddings:
    """The learned z on held-out episodes of the training and test settings."""
    input:
        model="results/runs/{env}/{method}/seed{seed}/model.pt",
        heldout=lambda w: pipeline.data_files(config, w.env, "heldout"),
        test=lambda w: pipeline.data_files(config, w.env, "test"),
    output:
        "results/eval/{env}/{method}/seed{seed}/embeddings.csv",
    params:
        stride=config["evaluation"]["embedding_stride"],
        fingerprint=model_fingerprint,
    log:
        "results/logs/embeddings/{env}/{method}/seed{seed}.log",
    benchmark:
        "results/benchmarks/embeddings/{env}/{method}/seed{seed}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    shell:
        "{PYTHON} -m hpm embeddings --model {input.model} --train-data {input.heldout}"
        " --test-data {input.test} --stride {params.stride} --out {output} --fingerprint {params.fingerprint}"
        " --threads {threads} > {log} 2>&1"


rule clustering:
    """k-means on z against the true settings (ARI, AMI, V-measure) and 2-D PCA."""
    input:
        "results/eval/{env}/{method}/seed{seed}/embeddings.csv",
    output:
        scores="results/eval/{env}/{method}/seed{seed}/clustering.csv",
        pca="results/eval/{env}/{method}/seed{seed}/pca.csv",
    params:
        seed=config["base_seed"],
    log:
        "results/logs/clustering/{env}/{method}/seed{seed}.log",
    benchmark:
        "results/benchmarks/clustering/{env}/{method}/seed{seed}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    shell:
        "{PYTHON} -m hpm clustering --embeddings {input} --seed {params.seed}"
        " --out {output.scores} --pca-out {output.pca} > {log} 2>&1"
