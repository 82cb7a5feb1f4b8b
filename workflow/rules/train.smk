rule train:
    """Iterative model-based RL for one (env, method, seed); resumes from its checkpoint."""
    input:
        data=lambda w: pipeline.data_files(config, w.env, "train"),
    output:
        model="results/runs/{env}/{method}/seed{seed}/model.pt",
        log_csv="results/runs/{env}/{method}/seed{seed}/log.csv",
    wildcard_constraints:
        method="|".join(METHODS_WITH_MODEL),
    params:
        spec=lambda w: pipeline.as_json(pipeline.train_spec(config, w.env, w.method, int(w.seed))),
        run_dir=lambda w: pipeline.run_dir(w.env, w.method, w.seed),
        device=config["device"],
        precision=config["planner"]["precision"],
    log:
        "results/logs/train/{env}/{method}/seed{seed}.log",
    benchmark:
        "results/benchmarks/train/{env}/{method}/seed{seed}.tsv"
    threads: config["threads"]["train"]
    resources:
        mem_mb=4000,
        runtime=24 * 60,
    shell:
        "{PYTHON} -m hpm train --spec '{params.spec}' --data {input.data}"
        " --run-dir {params.run_dir} --threads {threads} --device {params.device} --precision {params.precision} > {log} 2>&1"
