rule train:
    """Iterative model-based RL for one (env, method, seed); resumes from its checkpoint."""
    input:
        data=lambda w: pipeline.data_files(config, w.env, "train"),
    output:
        model=artifacts.MODEL,
        log_csv=artifacts.TRAINING_LOG,
    log:
        artifacts.job_log("train", artifacts.RUN_KEY),
    benchmark:
        artifacts.benchmark("train", artifacts.RUN_KEY)
    wildcard_constraints:
        method="|".join(METHODS_WITH_MODEL),
    threads: config["threads"]["train"]
    resources:
        mem_mb=4000,
        runtime=24 * 60,
    params:
        spec=lambda w: pipeline.as_json(pipeline.train_spec(config, w.env, w.method, int(w.seed))),
        run_dir=lambda w: pipeline.run_dir(w.env, w.method, w.seed),
        device=config["device"],
        precision=config["planner"]["precision"],
    shell:
        "hpm train --spec '{params.spec}' --data {input.data}"
        " --run-dir {params.run_dir} --threads {threads} --device {params.device} --precision {params.precision} > {log} 2>&1"
