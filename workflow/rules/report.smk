rule report:
    """The paper's tables and figures across every run (Snakemake's --report shows them)."""
    input:
        returns=lambda w: run_outputs("returns.csv"),
        prediction=lambda w: run_outputs("prediction.csv"),
        clustering=lambda w: run_outputs("clustering.csv"),
        pca=lambda w: run_outputs("pca.csv"),
        logs=lambda w: training_logs(),
        random=lambda w: [p for env in config["envs"] for p in pipeline.data_files(config, env, "test")],
    output:
        tables=[
            report(f"results/tables/{name}.{ext}", caption=f"../report/table_{name}.rst", category="Tables")
            if ext == "csv"
            else f"results/tables/{name}.{ext}"
            for name, ext in REPORT_TABLES
        ],
        figures=[
            report(
                f"results/figures/{name}.png",
                caption=f"../report/{caption}.rst",
                category="Figures",
            )
            for name, caption in report_figures()
        ],
        pdfs=[f"results/figures/{name}.pdf" for name, _ in report_figures()],
    params:
        envs=" ".join(pipeline.embedded_envs(config)),
    log:
        "results/logs/report.log",
    benchmark:
        "results/benchmarks/report.tsv"
    threads: 1
    resources:
        mem_mb=4000,
        runtime=60,
    shell:
        "{PYTHON} -m hpm report --returns {input.returns} --prediction {input.prediction}"
        " --clustering {input.clustering} --pca {input.pca} --logs {input.logs}"
        " --random-data {input.random} --envs {params.envs}"
        " --tables results/tables --figures results/figures > {log} 2>&1"
