rule collect:
    """Random-action episodes of one env in one setting of one split."""
    output:
        artifacts.DATA,
    log:
        artifacts.job_log("collect", artifacts.SETTING_KEY),
    benchmark:
        artifacts.benchmark("collect", artifacts.SETTING_KEY)
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    params:
        episodes=lambda w: config["collect"]["episodes_per_setting"][w.split],
        episode_length=lambda w: config["episode_length"][w.env],
        base_seed=config["base_seed"],
    shell:
        "hpm collect --env {wildcards.env} --split {wildcards.split}"
        " --setting {wildcards.setting} --episodes {params.episodes}"
        " --episode-length {params.episode_length} --base-seed {params.base_seed}"
        " --out {output} > {log} 2>&1"
