"""The config schema: the defaults and presets pass; each kind of bad input names its key."""

import collections
import copy

import pytest
import yaml

from hpm.config import ConfigError, load_config, validate_config


@pytest.fixture
def config(repo):
    return load_config(repo / "config.yaml")


# Every preset with the overlays its header says it goes on (table3_grid, hpm_sensitivity, table3_long_fit on table3).
PRESET_CHAINS = {"smoke": ["smoke"], "quick": ["quick"], "table3": ["table3"],
                 "table3_grid": ["table3", "table3_grid"], "hpm_sensitivity": ["table3", "hpm_sensitivity"],
                 "table3_long_fit": ["table3", "table3_long_fit"], "figure4": ["figure4"]}


def test_every_preset_is_tested(repo):
    assert sorted(PRESET_CHAINS) == sorted(p.stem for p in (repo / "workflow" / "presets").glob("*.yaml"))


@pytest.mark.parametrize("preset", PRESET_CHAINS)
def test_presets_validate(repo, preset):
    merged = load_config(repo / "config.yaml", *(repo / "workflow" / "presets" / f"{name}.yaml"
                                                 for name in PRESET_CHAINS[preset]))
    assert merged["episode_length"]["hopper"] > 0
    assert set(merged["methods"]) <= set(merged["method_table"])


def test_paper_protocol_in_defaults(config):
    assert config["envs"] == ["pendulum", "halfcheetah", "swimmer", "ant", "slim_humanoid", "hopper"]
    assert config["settings"]["factors"]["train"] == pytest.approx([0.75 + 0.05 * i for i in range(11)])
    assert config["settings"]["factors"]["test"] == [0.2, 0.4, 0.5, 0.7, 1.3, 1.5, 1.6, 1.8]


def set_key(config, dotted, value):
    *parents, last = dotted.split(".")
    node = config
    for part in parents:
        node = node[part]
    node[last] = value


@pytest.mark.parametrize(
    "key, value, named, fragment",
    [
        ("envs", ["pendulum", "walker"], "envs.1", "'walker' is not one of"),
        ("envs", [], "envs", "should be non-empty"),
        ("settings.factors.test", [], "settings.factors.test", "should be non-empty"),
        ("settings.factors.train", [0.75, 0.0], "settings.factors.train.1", "less than or equal to the minimum"),
        ("settings.factors.train", [0.75, -1.0], "settings.factors.train.1", "less than or equal to the minimum"),
        ("settings.combine", "zip", "settings.combine", "'zip' is not one of"),
        ("collect.episodes_per_setting.test", 0, "collect.episodes_per_setting.test", "less than the minimum"),
        ("episode_length.hopper", -5, "episode_length.hopper", "less than the minimum"),
        ("seeds", [], "seeds", "should be non-empty"),
        ("collect.episodes", 3, "collect", "'episodes' was unexpected"),
        ("extras", {}, "(top level)", "'extras' was unexpected"),
        ("methods", ["vanilla", "vanila"], "methods.1", "'vanila' is not in method_table"),
        ("methods", [], "methods", "should be non-empty"),
        ("method_table.vanilla", {"kind": "hpm2"}, "method_table.vanilla.kind", "'hpm2' is not one of"),
        ("method_table.hpm", {"kind": "hpm", "heads": 3}, "method_table.hpm.heads", "kind 'hpm' has no option 'heads'"),
        ("method_table.hpm", {"kind": "hpm", "similarity": "cosine"}, "method_table.hpm.similarity",
         "'cosine' is not one of"),
        ("method_table.hpm_k1.envs", ["pendulum", "walker"], "method_table.hpm_k1.envs.1", "'walker' is not one of"),
        ("method_table.ria.seeds", [0, 0], "method_table.ria.seeds", "has non-unique elements"),
        ("method_table.ria.seeds", [0, 7], "method_table.ria.seeds", "[7] not in seeds [0, 1, 2, 3, 4]"),
        ("method_table.ria.tau", 0, "method_table.ria.tau", "less than or equal to the minimum"),
        ("method_table.tmcl.heads", 1, "method_table.tmcl.heads", "less than the minimum"),
        ("evaluation.embedding_stride", 0, "evaluation.embedding_stride", "less than the minimum"),
        ("training.segment_length", 0, "training.segment_length", "less than the minimum"),
        ("planner.elites", 500, "planner.elites", "elites 500 exceed planner.population 200"),
        ("planner.particles", 7, "planner.particles", "not a multiple of model.ensemble_size"),
        ("planner.kind", "mppi", "planner.kind", "'mppi' is not one of ['cem', 'icem']"),
        ("planner.population_decay", 0.8, "planner.population_decay", "less than the minimum"),
        ("planner.keep_elites", 1.5, "planner.keep_elites", "greater than the maximum"),
        ("planner.bounds", "wrap", "planner.bounds", "'wrap' is not one of ['cap', 'clip']"),
        ("planner.execute", "last", "planner.execute", "'last' is not one of ['best', 'mean']"),
        ("planner.by_env", {"walker": {"horizon": 25}}, "planner.by_env", "'walker' was unexpected"),
        ("planner.by_env", {"pendulum": {"precision": "bfloat16"}}, "planner.by_env.pendulum",
         "'precision' was unexpected"),
        ("planner.by_env", {"pendulum": {"horizon": 0}}, "planner.by_env.pendulum.horizon", "less than the minimum"),
        ("planner.by_env", {"pendulum": {"elites": 500}}, "planner.by_env.pendulum.elites",
         "elites 500 exceed planner.population 200"),
        ("planner.by_env", {"pendulum": {"population": 10}}, "planner.by_env.pendulum.population",
         "elites 50 exceed planner.by_env.pendulum.population 10"),
        ("planner.by_env", {"pendulum": {"population": 10, "elites": 20}}, "planner.by_env.pendulum.elites",
         "elites 20 exceed planner.by_env.pendulum.population 10"),
        ("planner.by_env", {"ant": {"particles": 7}}, "planner.by_env.ant.particles", "not a multiple"),
        ("training.iterations", 0, "training.iterations", "less than the minimum"),
        ("training.epochs", -3, "training.epochs", "less than the minimum"),
        ("seeds", [0, -1], "seeds.1", "less than the minimum"),
        ("threads.train", 0, "threads.train", "less than the minimum"),
        ("evaluation.return_splits", [], "evaluation.return_splits", "should be non-empty"),
        ("device", "tpu", "device", "'tpu' is not one of"),
        # a whole-number float passes JSON Schema's integer, then fails in a job (argparse, range, shapes)
        ("training.epochs", 2.0, "training.epochs", "2.0 is not of type 'integer'"),
        ("seeds", [0.0], "seeds.0", "0.0 is not of type 'integer'"),
        ("episode_length.pendulum", 20.0, "episode_length.pendulum", "20.0 is not of type 'integer'"),
        ("training.learning_rate", "1e-3", "training.learning_rate", "YAML reads 1e-3 as text"),
        ("methods", ["vanilla", "hpm_beta0.3"], "methods.1", "'hpm_beta0.3' does not match"),  # a wildcard's name
        ("model.history_length", 200, "model.history_length", "not shorter than episode_length.pendulum 200"),
        ("evaluation.prediction_horizons", [1, 300], "evaluation.prediction_horizons.1",
         "300 exceeds episode_length.pendulum 200"),
        ("training.segment_length", 300, "training.segment_length", "300 exceeds episode_length.pendulum 200"),
        ("training.segments_per_trajectory", 100, "training.segments_per_trajectory", "more than batch_size 256"),
        ("method_table.tmcl.warmup_iterations", 50, "method_table.tmcl.warmup_iterations",
         "50 is not below training.iterations"),
        ("settings.factors.test", [0.5, 1.0], "settings.factors.test", "mass1_length1 are also training settings"),
        ("settings.factors.test", [0.5, 0.5000001], "settings.factors.test", "both get the id 'mass0.5_length0.5'"),
        ("settings.factors.test", [0.00001], "settings.factors.test", "a data file's name cannot hold"),
        ("settings.factors.test", [1.5], "settings.factors.test", "gets 1 test setting(s); clustering"),
        ("settings.factors.train", [1.0], "settings.factors.train", "gets 1 train setting(s); clustering"),
        ("methods", ["true_dynamics"], "methods", "no run learns a model"),
        # YAML's .nan and .inf pass every bound (each comparison with NaN is false)
        ("training.learning_rate", float("nan"), "training.learning_rate", "nan is not a finite number"),
        ("planner.alpha", float("inf"), "planner.alpha", "inf is not a finite number"),
        ("planner.keep_elites", 10**400, "planner.keep_elites", "greater than the maximum"),  # not an OverflowError
        ("method_table.hpm", {"kind": "hpm", "beta": float("nan")}, "method_table.hpm.beta",
         "nan is not a finite number"),
        # the report reads these entries by name: the gap's ends and the paper's methods
        ("method_table.cadm", {"kind": "tmcl"}, "method_table.cadm.kind", "the report reads the entry named 'cadm'"),
        ("method_table.true_dynamics", {"kind": "hpm"}, "method_table.true_dynamics.kind", "give a hpm variant"),
    ],
)
def test_bad_config_names_the_key(config, key, value, named, fragment):
    bad = copy.deepcopy(config)
    set_key(bad, key, value)
    with pytest.raises(ConfigError) as error:
        validate_config(bad)
    assert f"config key '{named}'" in str(error.value)
    assert fragment in str(error.value)


def test_tmcls_default_warm_up_is_named_where_it_would_cover_every_fit(config):
    short = copy.deepcopy(config)
    short["training"]["iterations"] = 3
    with pytest.raises(ConfigError, match=r"'method_table.tmcl.warmup_iterations': 3 \(the default\) is not below"):
        validate_config(short)
    short["methods"].remove("tmcl")  # a T-MCL entry that does not run is not checked
    validate_config(short)


def test_a_method_named_random_is_refused(config):
    bad = copy.deepcopy(config)
    bad["method_table"]["random"] = {"kind": "hpm"}
    bad["methods"].append("random")
    with pytest.raises(ConfigError, match=r"config key 'methods.\d+': 'random' names the random-action returns"):
        validate_config(bad)


def test_a_preset_that_is_not_a_mapping_is_named(repo, tmp_path):
    overlay = tmp_path / "list.yaml"
    overlay.write_text("- seeds\n")
    with pytest.raises(ConfigError, match=f"{overlay}: holds a list, not a mapping of config keys"):
        load_config(repo / "config.yaml", overlay)
    overlay.write_text("[]\n")  # an empty list is not an empty file
    with pytest.raises(ConfigError, match=f"{overlay}: holds a list"):
        load_config(repo / "config.yaml", overlay)
    overlay.write_text("")
    assert load_config(repo / "config.yaml", overlay) == load_config(repo / "config.yaml")


def test_a_key_given_twice_in_a_config_file_is_named(repo, tmp_path):
    """YAML keeps the last of two equal keys without a word: an overlay with `horizon` twice would
    run the second value alone."""
    overlay = tmp_path / "twice.yaml"
    overlay.write_text("seeds: [0]\nplanner:\n  horizon: 5\n  horizon: 10\n")
    with pytest.raises(ConfigError, match=f"{overlay}: line 4: key 'horizon' again \\(first at line 3\\)"):
        load_config(repo / "config.yaml", overlay)
    overlay.write_text("seeds: [0]\nplanner:\n  horizon: 5\n")
    assert load_config(repo / "config.yaml", overlay)["planner"]["horizon"] == 5
    # a merge key is not a key given twice, and the key after it overrides the merged one, as in YAML
    overlay.write_text("method_table:\n  hpm_a: &entry {kind: hpm, beta: 0.3}\n  hpm_b:\n    <<: *entry\n"
                       "    beta: 0.5\n")
    table = load_config(repo / "config.yaml", overlay)["method_table"]
    assert table["hpm_a"] == {"kind": "hpm", "beta": 0.3} and table["hpm_b"] == {"kind": "hpm", "beta": 0.5}


def test_preset_overlaying_an_unknown_key_is_refused(repo, tmp_path):
    overlay = tmp_path / "typo.yaml"
    overlay.write_text(yaml.safe_dump({"collect": {"episodes_per_settings": {"train": 1}}}))
    with pytest.raises(ConfigError, match="config key 'collect'.*'episodes_per_settings' was unexpected"):
        load_config(repo / "config.yaml", overlay)


def test_the_schemas_enums_are_the_codes_names():
    """The schema file states these enums for a reader; the code that acts on them is the other
    copy, so the two are tied here."""
    from hpm.config import config_schema
    from hpm.device import DEVICE_CHOICES
    from hpm.models.networks import ACTIVATIONS
    from hpm.settings import COMBINE_MODES, EVALUATION_SPLITS

    properties = config_schema()["properties"]
    assert properties["model"]["properties"]["activation"]["enum"] == list(ACTIVATIONS)
    assert properties["settings"]["properties"]["combine"]["enum"] == list(COMBINE_MODES)
    assert properties["device"]["enum"] == list(DEVICE_CHOICES)
    assert properties["evaluation"]["properties"]["return_splits"]["items"]["enum"] == list(EVALUATION_SPLITS)


def test_a_cem_jobs_spec_does_not_change_with_icems_options(config):
    """A CEM job's spec (Snakemake's params) leaves out iCEM's options, which CEM does not read,
    so that changing one reruns no CEM job; an iCEM job's spec carries them all, and an iCEM
    planner missing one is refused with the key's name."""
    from hpm import pipeline
    from hpm.specs import ICEM_OPTIONS, CEMConfig

    changed = copy.deepcopy(config)
    changed["planner"].update(noise_beta=0.0, bounds="clip", execute="mean")
    validate_config(changed)
    for spec in (pipeline.train_spec, pipeline.returns_spec):
        assert spec(changed, "halfcheetah", "cadm", 0) == spec(config, "halfcheetah", "cadm", 0)
        assert not set(ICEM_OPTIONS) & set(spec(config, "halfcheetah", "cadm", 0)["planner"])
    changed["planner"]["kind"] = "icem"
    icem_planner = pipeline.returns_spec(changed, "halfcheetah", "cadm", 0)["planner"]
    assert {key: icem_planner[key] for key in ("noise_beta", "bounds", "execute")} == {
        "noise_beta": 0.0, "bounds": "clip", "execute": "mean"}
    del icem_planner["keep_elites"]
    with pytest.raises(ValueError, match="kind 'icem' needs planner.keep_elites"):
        CEMConfig(**icem_planner)


def test_an_envs_planner_override_reaches_its_runs_only(config):
    """planner.by_env replaces the planner's keys for that env's training and returns runs; the
    other envs' runs keep theirs, and so their fingerprints (no retraining for an override
    elsewhere)."""
    from hpm import pipeline

    overridden = copy.deepcopy(config)
    overridden["planner"]["by_env"] = {"pendulum": {"horizon": 25, "kind": "icem"}}
    validate_config(overridden)
    train = pipeline.train_config(overridden, "pendulum", "vanilla", 0)
    assert (train.planner.horizon, train.planner.kind) == (25, "icem")
    assert pipeline.returns_spec(overridden, "pendulum", "vanilla", 0)["planner"]["horizon"] == 25
    assert pipeline.planner_config(overridden).horizon == config["planner"]["horizon"]
    assert pipeline.train_fingerprint(overridden, "pendulum", "vanilla", 0) != pipeline.train_fingerprint(
        config, "pendulum", "vanilla", 0)
    for env in ("halfcheetah", "ant"):
        assert pipeline.returns_spec(overridden, env, "cadm", 0) == pipeline.returns_spec(config, env, "cadm", 0)
        assert pipeline.train_fingerprint(overridden, env, "cadm", 0) == pipeline.train_fingerprint(
            config, env, "cadm", 0)


def test_a_later_option_at_its_recorded_value_leaves_a_runs_spec_and_fingerprint_as_they_were(config):
    """RIA's pairwise_terms came after RIA runs were recorded: at "project" it is not written into
    the spec (their fingerprints hold), and the method reads the default; "upstream" changes it.
    Likewise T-MCL's head_choice at "loss"."""
    from hpm import catalog, pipeline

    plain = pipeline.train_spec(config, "pendulum", "ria", 0)
    assert "pairwise_terms" not in plain["method_options"]
    explicit = {**config, "method_table": {**config["method_table"],
                                           "ria": {"kind": "ria", "pairwise_terms": "project"}}}
    assert pipeline.train_fingerprint(explicit, "pendulum", "ria", 0) == pipeline.train_fingerprint(
        config, "pendulum", "ria", 0)
    assert "head_choice" not in pipeline.train_spec(config, "pendulum", "tmcl", 0)["method_options"]
    for (kind, name), recorded in catalog.LATER_OPTION_DEFAULTS.items():
        assert catalog.method_kind(kind).options[name] == recorded, (kind, name)  # what a recorded run reads
    upstream = {**config, "method_table": {**config["method_table"],
                                           "ria": {"kind": "ria", "pairwise_terms": "upstream"}}}
    assert pipeline.train_spec(upstream, "pendulum", "ria", 0)["method_options"]["pairwise_terms"] == "upstream"
    assert pipeline.train_fingerprint(upstream, "pendulum", "ria", 0) != pipeline.train_fingerprint(
        config, "pendulum", "ria", 0)


def test_an_entrys_seeds_narrow_its_runs_only(config):
    """method_table.<m>.seeds runs that method for those of `seeds` only (a slice with more seeds
    for some methods); the runs it keeps, and every other method's, keep their fingerprints."""
    from hpm import pipeline

    narrowed = copy.deepcopy(config)
    narrowed["seeds"] = [0, 1, 2]
    narrowed["method_table"]["vanilla"]["seeds"] = [1, 0]
    validate_config(narrowed)
    runs = list(pipeline.runs(narrowed))
    assert sorted(seed for env, method, seed in runs if (env, method) == ("pendulum", "vanilla")) == [0, 1]
    assert sorted(seed for env, method, seed in runs if (env, method) == ("pendulum", "ria")) == [0, 1, 2]
    assert "results/eval/pendulum/vanilla/seed2/returns.csv" not in pipeline.evaluation_targets(narrowed)
    for method in ("vanilla", "ria"):
        assert pipeline.train_fingerprint(narrowed, "pendulum", method, 1) == pipeline.train_fingerprint(
            config, "pendulum", method, 1)


def _figure4(repo, *overlays):
    return load_config(repo / "config.yaml", repo / "workflow/presets/figure4.yaml",
                       *(repo / overlay for overlay in overlays))


def _figure4_with_the_quick_model(repo):
    """The figure4 preset with the quick preset's 3 x 128 model, which most recorded slices ran."""
    config = _figure4(repo)
    quick = load_config(repo / "config.yaml", repo / "workflow/presets/quick.yaml")
    config["model"] = {**config["model"], "hidden": quick["model"]["hidden"], "layers": quick["model"]["layers"]}
    validate_config(config)
    return config


def _assert_same_train_fingerprints(config, other, runs):
    """Each (env, method, seed) in `runs` trains the same in `config` as in `other`."""
    from hpm import pipeline

    for env, method, seed in runs:
        assert pipeline.train_fingerprint(config, env, method, seed) == pipeline.train_fingerprint(
            other, env, method, seed), (env, method, seed)


def _assert_narrows_only(config, full, narrowed):
    """A slice's config equals the preset's but for the `narrowed` keys, and each of its runs has the
    preset's train fingerprint (so the recorded runs are the preset's own)."""
    from hpm import pipeline

    assert {k: v for k, v in config.items() if k not in narrowed} == \
        {k: v for k, v in full.items() if k not in narrowed}
    _assert_same_train_fingerprints(config, full, pipeline.runs(config))


def test_the_figure4_preset_fits_the_papers_model(repo):
    model = _figure4(repo)["model"]
    assert model == load_config(repo / "config.yaml")["model"]
    assert (model["hidden"], model["layers"]) == (200, 4)


@pytest.mark.parametrize("slice_name", ["figure4", "figure4-ant", "figure4-pendulum", "figure4-pendulum-baselines",
                                        "figure4-pendulum-hpm-ria", "figure4-rounds"])
def test_the_3x128_figure4_slices_pin_the_model_they_were_recorded_with(repo, slice_name):
    """These slices' recorded runs fit 3 x 128, not the preset's model: each overlay pins it, so it
    gives its recorded runs' fingerprints."""
    from hpm import pipeline

    config = _figure4(repo, f"runs/{slice_name}/slice.yaml")
    full = _figure4_with_the_quick_model(repo)
    assert (config["model"]["hidden"], config["model"]["layers"]) == (128, 3)
    assert config["model"] == full["model"]
    full["training"]["iterations"] = config["training"]["iterations"]  # the two slices with other rounds
    _assert_same_train_fingerprints(config, full, pipeline.runs(config))


def test_the_figure4_slice_runs_the_claims_pair_for_three_seeds_and_the_rest_for_two(repo):
    from hpm import pipeline

    config = _figure4(repo, "runs/figure4/slice.yaml")
    counts = collections.Counter(method for _, method, _ in pipeline.runs(config))
    assert counts == {"hpm": 3, "ria": 3, "true_dynamics": 3, "vanilla": 2, "oracle": 2, "cadm": 2, "tmcl": 2}


def test_the_figure4_rounds_slice_doubles_the_rounds_of_vanilla_hpm_and_oracle_on_halfcheetah(repo):
    from hpm import pipeline

    config = _figure4(repo, "runs/figure4-rounds/slice.yaml")
    assert sorted(pipeline.runs(config)) == [("halfcheetah", "hpm", 0), ("halfcheetah", "hpm", 1),
                                            ("halfcheetah", "oracle", 0), ("halfcheetah", "true_dynamics", 0),
                                            ("halfcheetah", "vanilla", 0), ("halfcheetah", "vanilla", 1)]
    assert config["method_table"]["hpm"]["similarity_refresh"] == 20  # the preset's HPM, which the overlay keeps
    assert config["training"]["iterations"] == 24  # 23 rounds of MPC episodes after the random data's fit
    full = _figure4(repo)
    assert {k: v for k, v in config["training"].items() if k != "iterations"} == \
        {k: v for k, v in full["training"].items() if k != "iterations"}


def test_the_figure4_paper_model_slice_narrows_the_preset_only(repo):
    from hpm import pipeline

    config = _figure4(repo, "runs/figure4-paper-model/slice.yaml")
    seeds_by_method = {"cadm": (0, 1, 2), "hpm": (0, 1, 2), "oracle": (0, 1), "ria": (0, 1), "tmcl": (0, 1, 2),
                       "true_dynamics": (0,), "vanilla": (0, 1, 2)}
    assert sorted(pipeline.runs(config)) == [("halfcheetah", method, seed)
                                            for method in sorted(seeds_by_method) for seed in seeds_by_method[method]]
    full = _figure4(repo)
    assert config["model"] == full["model"]  # the paper's: test_the_figure4_preset_fits_the_papers_model
    # each keeps the preset's options
    for method in ("cadm", "hpm", "tmcl"):  # all three seeds, and HPM's similarity refresh 20
        assert config["method_table"][method] == full["method_table"][method]
    for method, seeds in (("ria", [0, 1]), ("oracle", [0, 1])):
        assert config["method_table"][method] == {**full["method_table"][method], "seeds": seeds}
    _assert_narrows_only(config, full, {"envs", "seeds", "methods", "method_table"})


def test_the_figure4_pendulum_slice_runs_vanilla_oracle_hpm_and_true_dynamics_on_pendulum_for_3_seeds(repo):
    from hpm import pipeline

    config = _figure4(repo, "runs/figure4-pendulum/slice.yaml")
    assert sorted(pipeline.runs(config)) == [("pendulum", method, seed)
                                            for method in ("hpm", "oracle", "true_dynamics", "vanilla")
                                            for seed in (0, 1, 2)]
    assert pipeline.planner_config(config, "pendulum").horizon == 25  # the preset's pendulum planner
    # its fingerprints: test_the_3x128_figure4_slices_pin_the_model_they_were_recorded_with


def test_the_figure4_pendulum_baselines_slice_runs_every_method_on_pendulum_with_5_fits(repo):
    from hpm import pipeline

    config = _figure4(repo, "runs/figure4-pendulum-baselines/slice.yaml")
    methods = ("cadm", "hpm", "oracle", "ria", "tmcl", "true_dynamics", "vanilla")
    assert sorted(pipeline.runs(config)) == [("pendulum", method, seed) for method in methods for seed in (0, 1, 2)]
    assert config["training"]["iterations"] == 5  # 4 rounds of MPC episodes after the random data's fit
    assert pipeline.planner_config(config, "pendulum").horizon == 25
    full = _figure4(repo)
    assert {k: v for k, v in config["training"].items() if k != "iterations"} == \
        {k: v for k, v in full["training"].items() if k != "iterations"}
    assert config["method_table"]["hpm"]["similarity_refresh"] == 20


def test_the_figure5_pendulum_slice_runs_figure_5s_variants_at_the_pendulum_baselines_budget(repo):
    """k = 1, 2, 3 (hpm), 4, 5 and Euclidean HPM on pendulum for 3 seeds, each variant differing from the
    preset's hpm in its ablated option alone (so the report pairs them for Figure 5's claims), and
    hpm and true_dynamics the very runs of the pendulum-baselines slice."""
    from hpm import pipeline

    config = _figure4(repo, "runs/figure5-pendulum/slice.yaml")
    methods = ("hpm", "hpm_euclidean", "hpm_k1", "hpm_k2", "hpm_k4", "hpm_k5", "true_dynamics")
    assert sorted(pipeline.runs(config)) == [("pendulum", method, seed) for method in methods for seed in (0, 1, 2)]
    variants = pipeline.ablation_variants(config)
    assert variants["top_k"] == {"1": "hpm_k1", "2": "hpm_k2", "3": "hpm", "4": "hpm_k4", "5": "hpm_k5"}
    assert variants["similarity"] == {"cde": "hpm", "euclidean": "hpm_euclidean"}
    baselines = _figure4(repo, "runs/figure4-pendulum-baselines/slice.yaml")
    _assert_same_train_fingerprints(config, baselines, [("pendulum", method, seed)
                                                        for method in ("hpm", "true_dynamics") for seed in (0, 1, 2)])


def test_the_figure4_pendulum_hpm_ria_slice_runs_the_pair_for_8_seeds_at_the_pendulum_baselines_budget(repo):
    """HPM, RIA and true_dynamics on pendulum at seeds 0-7, the first three seeds of each with the
    configs of the pendulum-baselines slice (whose three seeds could not separate RIA from HPM)."""
    from hpm import pipeline

    config = _figure4(repo, "runs/figure4-pendulum-hpm-ria/slice.yaml")
    methods = ("hpm", "ria", "true_dynamics")
    assert sorted(pipeline.runs(config)) == [("pendulum", method, seed) for method in methods for seed in range(8)]
    baselines = _figure4(repo, "runs/figure4-pendulum-baselines/slice.yaml")
    _assert_same_train_fingerprints(config, baselines, [("pendulum", method, seed)
                                                        for method in methods for seed in (0, 1, 2)])


def test_the_figure5_pendulum_8_seeds_slice_extends_figure5_to_the_hpm_ria_slices_8_seeds(repo):
    """Figure 5's HPM variants (k = 1, 2, 4, 5 and Euclidean) on pendulum at seeds 0-7 beside HPM and
    true_dynamics: their first three seeds the figure5-pendulum slice's runs, HPM's and true_dynamics'
    eight those of the hpm-ria slice (which this slice's directory starts from)."""
    from hpm import pipeline

    config = _figure4(repo, "runs/figure5-pendulum-8-seeds/slice.yaml")
    methods = ("hpm", "hpm_euclidean", "hpm_k1", "hpm_k2", "hpm_k4", "hpm_k5", "true_dynamics")
    assert sorted(pipeline.runs(config)) == [("pendulum", method, seed) for method in methods for seed in range(8)]
    variants = pipeline.ablation_variants(config)
    assert variants["top_k"] == {"1": "hpm_k1", "2": "hpm_k2", "3": "hpm", "4": "hpm_k4", "5": "hpm_k5"}
    assert variants["similarity"] == {"cde": "hpm", "euclidean": "hpm_euclidean"}
    figure5 = _figure4(repo, "runs/figure5-pendulum/slice.yaml")
    _assert_same_train_fingerprints(config, figure5, [("pendulum", method, seed) for method in methods[1:-1]
                                                      for seed in (0, 1, 2)])
    hpm_ria = _figure4(repo, "runs/figure4-pendulum-hpm-ria/slice.yaml")
    _assert_same_train_fingerprints(config, hpm_ria, [("pendulum", method, seed)
                                                      for method in ("hpm", "true_dynamics") for seed in range(8)])


def test_the_figure4_pendulum_upstream_forms_slice_puts_the_code_forms_beside_the_pendulum_baselines_slice(repo):
    """RIA with pairwise_terms: upstream and T-MCL with head_choice: upstream at seeds 0-4, each
    differing from the preset's entry in that option alone, beside CaDM, HPM, T-MCL and
    true_dynamics, whose seeds 0-2 are the pendulum-baselines slice's very runs (the same configs; its RIA is the
    default form's)."""
    from hpm import pipeline

    config = _figure4(repo, "runs/figure4-pendulum-upstream-forms/slice.yaml")
    methods = ("cadm", "hpm", "ria_upstream", "tmcl", "tmcl_upstream", "true_dynamics")
    assert sorted(pipeline.runs(config)) == [("pendulum", method, seed) for method in methods for seed in range(5)]
    for variant, (base, option, value) in {"ria_upstream": ("ria", "pairwise_terms", "upstream"),
                                           "tmcl_upstream": ("tmcl", "head_choice", "upstream")}.items():
        options = pipeline.train_spec(config, "pendulum", variant, 0)["method_options"]
        assert options == {**pipeline.train_spec(config, "pendulum", base, 0)["method_options"], option: value}
    baselines = _figure4(repo, "runs/figure4-pendulum-baselines/slice.yaml")
    shared = [("pendulum", method, seed) for method in ("cadm", "hpm", "tmcl", "true_dynamics") for seed in range(3)]
    _assert_same_train_fingerprints(config, baselines, shared)


def test_the_figure4_ant_paper_model_slice_runs_vanilla_and_true_dynamics_on_ant_at_the_presets_model(repo):
    from hpm import pipeline

    config = _figure4(repo, "runs/figure4-ant-paper-model/slice.yaml")
    assert sorted(pipeline.runs(config)) == [("ant", "true_dynamics", 0), ("ant", "vanilla", 0)]
    _assert_narrows_only(config, _figure4(repo), {"envs", "seeds", "methods"})  # the 4 x 200 model kept


def test_the_figure4_ant_slice_runs_hpm_and_true_dynamics_on_ant_for_seed_0(repo):
    from hpm import pipeline

    config = _figure4(repo, "runs/figure4-ant/slice.yaml")
    assert sorted(pipeline.runs(config)) == [("ant", "hpm", 0), ("ant", "true_dynamics", 0)]
    # its fingerprints: test_the_3x128_figure4_slices_pin_the_model_they_were_recorded_with
