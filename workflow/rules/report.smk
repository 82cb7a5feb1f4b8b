rule report:
    """The paper's tables and figures across every run (Snakemake's --report shows them)."""
    input:
        returns=lambda w: pipeline.run_files(config, artifacts.RETURNS) + pipeline.random_returns_files(config),
        prediction=lambda w: pipeline.run_files(config, artifacts.PREDICTION),
        clustering=lambda w: pipeline.run_files(config, artifacts.CLUSTERING),
        pca=lambda w: pipeline.run_files(config, artifacts.PCA),
        logs=lambda w: pipeline.run_files(config, artifacts.TRAINING_LOG),
    output:
        tables=[
            (
                report(f"{artifacts.TABLES}/{name}.{ext}", caption=f"../report/table_{name}.rst", category="Tables")
                if ext == "csv"
                else f"{artifacts.TABLES}/{name}.{ext}"
            )
            for name, formats in artifacts.REPORT_TABLES.items()
            for ext in formats
        ],
        figures=[
            report(
                f"{artifacts.FIGURES}/{name}.{artifacts.FIGURE_FORMATS[0]}",
                caption=f"../report/{caption}.rst",
                category="Figures",
            )
            for name, caption in REPORT_FIGURES.items()
        ],
        other_formats=[
            f"{artifacts.FIGURES}/{name}.{ext}" for name in REPORT_FIGURES for ext in artifacts.FIGURE_FORMATS[1:]
        ],
    log:
        artifacts.REPORT_LOG,
    benchmark:
        artifacts.REPORT_BENCHMARK
    threads: 1
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        envs=" ".join(pipeline.embedded_envs(config)),
        ablations=pipeline.as_json(pipeline.ablation_variants(config)),
        tables=lambda w, output: os.path.dirname(output.tables[0]),
        figures=lambda w, output: os.path.dirname(output.figures[0]),
    shell:
        "hpm report --returns {input.returns} --prediction {input.prediction}"
        " --clustering {input.clustering} --pca {input.pca} --logs {input.logs}"
        " --envs {params.envs} --ablations '{params.ablations}'"
        " --tables {params.tables} --figures {params.figures} > {log} 2>&1"
