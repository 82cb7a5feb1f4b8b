"""The report stage on small known result tables: numbers checkable by hand, reproducible
intervals, the claims' verdicts, and figures that exist."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from workflow_runs import REPO

from hpm import artifacts, pipeline
from hpm.cli import main
from hpm.config import load_config
from hpm.report import figures, tables
from hpm.report.claims import claims as judged_claims
from hpm.report.stats import bootstrap_ci, iqm

# Figure 5's variants of the paper's config.yaml: hpm_k1 ... hpm_k5 and hpm_euclidean
ABLATIONS = pipeline.ablation_variants(load_config(REPO / "config.yaml"))


def returns_rows(env, method, per_seed_setting):
    """per_seed_setting: {seed: {setting: return}}, one episode each."""
    return [{"env": env, "method": method, "seed": seed, "split": "test", "setting": setting, "episode": 0,
             "return": value} for seed, settings in per_seed_setting.items() for setting, value in settings.items()]


def same(values):
    """The same return in settings a and b, per seed."""
    return {seed: {"a": v, "b": v} for seed, v in enumerate(values)}


def known_returns():
    rows = []
    rows += returns_rows("pendulum", "hpm", {0: {"a": -100, "b": -300}, 1: {"a": -200, "b": -400}})
    rows += returns_rows("pendulum", "hpm_k1", {0: {"a": -400, "b": -400}, 1: {"a": -500, "b": -500}})
    rows += returns_rows("pendulum", "hpm_euclidean", {0: {"a": -150, "b": -150}, 1: {"a": -250, "b": -250}})
    rows += returns_rows("halfcheetah", "hpm", {0: {"a": 120}, 1: {"a": 100}})
    rows += returns_rows("halfcheetah", "ria", {0: {"a": 100}, 1: {"a": 80}})
    rows += returns_rows("halfcheetah", "hpm_euclidean", {0: {"a": 200}, 1: {"a": 200}})
    return pd.DataFrame(rows)


def known_scores(aris_by_method=None):
    """Clustering scores of pendulum, seed by seed (two seeds unless given)."""
    aris_by_method = aris_by_method or {"hpm": (0.9, 0.7), "ria": (0.5, 0.6), "cadm": (0.3, 0.3), "tmcl": (0.0, 0.1)}
    rows = []
    for method, aris in aris_by_method.items():
        for seed, ari in enumerate(aris):
            for split in ("heldout", "test"):
                rows.append({"env": "pendulum", "method": method, "seed": seed, "split": split, "settings": 8,
                             "points": 100, "ari": ari, "ami": ari / 2, "v_measure": ari / 4})
    return pd.DataFrame(rows)


def test_bootstrap_interval_is_reproducible_and_brackets_the_mean():
    values = [1.0, 2.0, 4.0, 7.0]
    low, high = bootstrap_ci(values, seed=0)
    assert (low, high) == bootstrap_ci(values, seed=0)
    assert 1.0 <= low < np.mean(values) < high <= 7.0
    assert bootstrap_ci([3.0, 3.0]) == (3.0, 3.0)
    assert all(np.isnan(bootstrap_ci([3.0])))


def test_interquartile_mean_drops_the_outer_quarters():
    assert iqm([1, 2, 3, 4, 5, 6, 7, 100]) == pytest.approx(np.mean([3, 4, 5, 6]))


def test_returns_tables_by_hand():
    summary = tables.returns_table(known_returns()).set_index(["env", "method"])
    # hpm pendulum: seed means -200 and -300 -> mean -250; settings a (-150), b (-350): IQM of 2 = mean
    assert summary.loc[("pendulum", "hpm"), "mean"] == -250
    assert summary.loc[("pendulum", "hpm"), "seeds"] == 2 and summary.loc[("pendulum", "hpm"), "settings"] == 2
    assert summary.loc[("pendulum", "hpm"), "iqm"] == pytest.approx(-250)
    low, high = summary.loc[("pendulum", "hpm"), ["ci_low", "ci_high"]]
    assert -300 <= low <= -250 <= high <= -200
    by_setting = tables.returns_by_setting(known_returns()).set_index(["env", "method", "setting"])
    assert by_setting.loc[("pendulum", "hpm", "b"), "mean"] == -350


def test_clustering_table_and_paper_comparison_by_hand():
    clustering = tables.clustering_table(known_scores())
    row = clustering.set_index(["env", "method", "split"]).loc[("pendulum", "hpm", "test")]
    assert row["ari"] == pytest.approx(0.8) and row["ami"] == pytest.approx(0.4) and row["seeds"] == 2
    assert row["ari_ci_low"] >= 0.7 and row["ari_ci_high"] <= 0.9
    comparison = tables.paper_vs_measured(clustering).set_index(["env", "method", "metric"])
    assert comparison.loc[("pendulum", "hpm", "ari"), "paper"] == 0.971
    assert comparison.loc[("pendulum", "hpm", "ari"), "difference"] == pytest.approx(0.8 - 0.971)
    assert np.isnan(comparison.loc[("swimmer", "hpm", "ari"), "measured"])  # not run


def test_table3_has_the_papers_layout():
    layout = tables.table3_layout(tables.paper_vs_measured(tables.clustering_table(known_scores())))
    # the paper's rows and columns: envs in its order; ARI, AMI, V-measure x TMCL, CaDM, RIA, HPM
    assert layout["env"].tolist() == ["halfcheetah", "pendulum", "slim_humanoid", "swimmer"]
    assert list(layout.columns[1:]) == [f"{m} {method}" for m in ("ari", "ami", "v_measure")
                                        for method in ("tmcl", "cadm", "ria", "hpm")]
    row = layout.set_index("env").loc["pendulum"]
    assert row["ari hpm"].startswith("0.800 [0.70, 0.90] / 0.971")
    assert row["ami tmcl"].endswith(" / 0.054")
    assert layout.set_index("env").loc["swimmer", "ari ria"] == "not run / 0.586"


def test_paper_comparison_scores_the_training_split_and_shows_the_others():
    scores = known_scores()
    scores.loc[scores["split"] == "test", "ari"] = 0.1
    scores["ari_episode"] = 0.95
    comparison = tables.paper_vs_measured(tables.clustering_table(scores)).set_index(["env", "method", "metric"])
    row = comparison.loc[("pendulum", "hpm", "ari")]
    assert row["split"] == "heldout" and row["measured"] == pytest.approx(0.8)
    assert row["test_split"] == pytest.approx(0.1) and row["per_episode"] == pytest.approx(0.95)
    assert row["ci_low"] >= 0.7 and row["ci_high"] <= 0.9
    with pytest.raises(ValueError, match="unknown split 'train' \\(known: heldout, test\\)"):
        tables.paper_vs_measured(tables.clustering_table(scores), split="train")


def learned_returns():
    """Three seeds of every method, two test settings; random actions (one seed) and true_dynamics
    at both ends: pendulum's gap is -1000 to -100, halfcheetah's -50 to 950."""
    rows = returns_rows("pendulum", "random", {0: {"a": -1000, "b": -1000}})
    rows += returns_rows("pendulum", "true_dynamics", same([-100, -100, -100]))
    rows += returns_rows("pendulum", "hpm", {0: {"a": -200, "b": -300}, 1: {"a": -250, "b": -350},
                                             2: {"a": -220, "b": -320}})            # -273.3, gap 81%
    rows += returns_rows("pendulum", "hpm_k1", same([-600, -650, -620]))          # -623.3, gap 42%
    rows += returns_rows("pendulum", "hpm_euclidean", same([-150, -160, -170]))   # -160, gap 93%
    rows += returns_rows("halfcheetah", "random", {0: {"a": -50, "b": -50}})
    rows += returns_rows("halfcheetah", "true_dynamics", same([950, 950, 950]))
    rows += returns_rows("halfcheetah", "hpm", same([320, 300, 310]))             # gap 36%
    rows += returns_rows("halfcheetah", "ria", same([200, 215, 190]))             # gap 25.2%
    rows += returns_rows("halfcheetah", "hpm_euclidean", same([100, 110, 90]))    # gap 15%: did not learn
    return pd.DataFrame(rows)


def three_seed_scores():
    return known_scores({"hpm": (0.9, 0.85, 0.8), "ria": (0.5, 0.6, 0.55), "cadm": (0.3, 0.3, 0.35),
                         "tmcl": (0.0, 0.1, 0.05)})


def verdicts_of(returns, scores):
    table = judged_claims(tables.returns_table(returns), tables.clustering_table(scores), ABLATIONS)
    return table.set_index("claim")


def test_claim_verdicts_need_apart_intervals_three_seeds_and_agents_that_learned():
    claims = verdicts_of(learned_returns(), three_seed_scores())
    verdicts = claims["verdict"]
    # halfcheetah 310 [300, 320] > 202 [190, 215] holds, but the claim names ant too, which did not run
    assert verdicts["hpm_beats_ria_returns"] == "inconclusive"
    evidence = claims.loc["hpm_beats_ria_returns", "evidence"]
    assert "(the intervals are apart); not run: ant" in evidence and "gap closed 36% [35%, 37%]" in evidence
    assert verdicts["hpm_clusters_best"] == "holds"           # 0.85 [0.8, 0.9] above 0.55, 0.32, 0.05
    # k = 3 (hpm): -273 [-300, -250] above k = 1's -623 holds; k = 2, 4 and 5 did not run
    assert verdicts["k_above_1_beats_k1"] == "inconclusive"
    assert "not run: pendulum k=2 vs k=1, pendulum k=4 vs k=1, pendulum k=5 vs k=1" in claims.loc[
        "k_above_1_beats_k1", "evidence"]
    k1_and_k3 = {"top_k": {"1": "hpm_k1", "3": "hpm"}, "similarity": ABLATIONS["similarity"]}  # a config without
    claim = judged_claims(tables.returns_table(learned_returns()), tables.clustering_table(three_seed_scores()),
                          k1_and_k3).set_index("claim").loc["k_above_1_beats_k1"]  # k = 2, 4, 5: Figure 5's k still
    assert claim["verdict"] == "inconclusive" and "not run: pendulum k=2 vs k=1" in claim["evidence"]
    returns = learned_returns()
    halfcheetah = returns[(returns["env"] == "halfcheetah") & ~returns["method"].str.startswith("hpm_")]
    variants = returns[(returns["env"] == "pendulum") & (returns["method"] == "hpm")]
    complete = pd.concat([returns, halfcheetah.assign(env="ant")]
                         + [variants.assign(method=f"hpm_k{k}") for k in (2, 4, 5)])
    verdicts = verdicts_of(complete, three_seed_scores())["verdict"]
    assert verdicts["hpm_beats_ria_returns"] == "holds" and verdicts["k_above_1_beats_k1"] == "holds"
    # pendulum: euclidean's interval lies above cde's (does not hold); halfcheetah: euclidean did not learn
    assert verdicts["cde_beats_euclidean"] == "does not hold"
    evidence = claims.loc["cde_beats_euclidean", "evidence"]
    assert "halfcheetah: hpm" in evidence
    assert "hpm_euclidean did not learn the task: closes 15.0% of the gap" in evidence
    empty = judged_claims(tables.returns_table(learned_returns()).iloc[0:0],
                          tables.clustering_table(three_seed_scores()).iloc[0:0], ABLATIONS)
    assert set(empty["verdict"]) == {"not run"}


def test_hpm_against_every_baseline_is_judged_comparison_by_comparison():
    returns = pd.DataFrame(learned_returns().to_dict("records")
                           + returns_rows("pendulum", "cadm", same([-500, -520, -510]))   # below hpm's -273
                           + returns_rows("pendulum", "tmcl", same([-260, -300, -280]))   # overlaps hpm's interval
                           + returns_rows("pendulum", "ria", same([-900, -920, -910])))   # 10% of the gap
    claim = verdicts_of(returns, three_seed_scores()).loc["hpm_beats_baselines_returns"]
    assert claim["verdict"] == "inconclusive"
    evidence = claim["evidence"]
    assert "pendulum against cadm: hpm -273.3" in evidence and "vs cadm -510.0" in evidence
    assert "pendulum against tmcl" in evidence and "the 95% intervals overlap" in evidence
    assert "ria did not learn the task: closes 10.0% of the gap" in evidence
    assert "halfcheetah against ria: hpm 310.0" in evidence  # holds there, as in hpm_beats_ria_returns
    assert "not run: ant against tmcl, ant against cadm, ant against ria, halfcheetah against tmcl" in evidence
    tmcl = (returns["env"] == "pendulum") & (returns["method"] == "tmcl")
    returns.loc[tmcl, "return"] = returns.loc[tmcl, "seed"].map({0: -120, 1: -130, 2: -110})  # above hpm's interval
    assert verdicts_of(returns, three_seed_scores()).loc["hpm_beats_baselines_returns", "verdict"] == "does not hold"
    learned_pair = returns[returns["env"] == "halfcheetah"]
    claim = verdicts_of(learned_pair, three_seed_scores()).loc["hpm_beats_baselines_returns"]
    assert claim["verdict"] == "inconclusive"  # the one comparison that ran holds; the other eight did not run
    assert "halfcheetah against ria: hpm 310.0" in claim["evidence"] and "holds (the intervals are apart)" in claim[
        "evidence"]
    assert "not run: ant against tmcl" in claim["evidence"]


def test_a_verdict_on_overlapping_intervals_is_inconclusive():
    returns = learned_returns()
    ria = (returns["env"] == "halfcheetah") & (returns["method"] == "ria")
    returns.loc[ria, "return"] = returns.loc[ria, "seed"].map({0: 250, 1: 330, 2: 290})  # 290 [250, 330] vs 310
    assert verdicts_of(returns, three_seed_scores()).loc["hpm_beats_ria_returns", "verdict"] == "inconclusive"
    # ria's mean higher, its interval around hpm's
    returns.loc[ria, "return"] = returns.loc[ria, "seed"].map({0: 290, 1: 400, 2: 340})
    claims = verdicts_of(returns, three_seed_scores())
    assert claims.loc["hpm_beats_ria_returns", "verdict"] == "inconclusive"  # not "does not hold": noise
    assert "the 95% intervals overlap" in claims.loc["hpm_beats_ria_returns", "evidence"]
    scores = three_seed_scores()
    scores.loc[scores["method"] == "ria", "ari"] = scores.loc[scores["method"] == "ria", "seed"].map({0: 0.7, 1: 0.9,
                                                                                                      2: 0.8})
    assert verdicts_of(learned_returns(), scores).loc["hpm_clusters_best", "verdict"] == "inconclusive"
    scores.loc[scores["method"] == "ria", "ari"] = 0.95  # ria above hpm's whole interval
    claims = verdicts_of(learned_returns(), scores)
    assert claims.loc["hpm_clusters_best", "verdict"] == "does not hold"
    assert "best baseline ria 0.950" in claims.loc["hpm_clusters_best", "evidence"]


def test_a_verdict_with_one_seed_is_inconclusive():
    returns = learned_returns()
    claims = verdicts_of(returns[returns["seed"] == 0], known_scores({m: a[:1] for m, a in
                                                                      [("hpm", (0.9,)), ("ria", (0.5,)),
                                                                       ("cadm", (0.3,)), ("tmcl", (0.0,))]}))
    assert set(claims["verdict"]) == {"inconclusive"}
    assert "ran 1 seed(s), fewer than 3" in claims.loc["hpm_beats_ria_returns", "evidence"]
    assert "ran 1 seed(s)" in claims.loc["hpm_clusters_best", "evidence"]


def test_a_method_below_the_learning_floor_makes_the_claim_inconclusive():
    returns = learned_returns()
    ria = (returns["env"] == "halfcheetah") & (returns["method"] == "ria")
    returns.loc[ria, "return"] -= 100  # ria 101.7: 15.1% of the gap; hpm still far above it
    claims = verdicts_of(returns, three_seed_scores())
    assert claims.loc["hpm_beats_ria_returns", "verdict"] == "inconclusive"
    assert "ria did not learn the task: closes 15.1% of the gap, under 25%" in claims.loc["hpm_beats_ria_returns",
                                                                                          "evidence"]
    returns["return"] = returns["return"].astype(float)
    returns.loc[ria, "return"] = 199.6  # 24.96% of the gap: the tables' whole percent shows 25%, the floor's
    evidence = verdicts_of(returns, three_seed_scores()).loc["hpm_beats_ria_returns", "evidence"]
    assert "ria did not learn the task: closes 24.9% of the gap, under 25%" in evidence
    returns.loc[ria, "return"] = 199.9999999  # a hair under the floor reads under it too
    evidence = verdicts_of(returns, three_seed_scores()).loc["hpm_beats_ria_returns", "evidence"]
    assert "ria did not learn the task: closes 24.9% of the gap, under 25%" in evidence
    no_references = returns[~returns["method"].isin(["random", "true_dynamics"])]
    claims = verdicts_of(no_references, three_seed_scores())
    assert claims.loc["hpm_beats_ria_returns", "verdict"] == "inconclusive"
    assert "learning not checked" in claims.loc["hpm_beats_ria_returns", "evidence"]


def test_the_learning_floor_reads_the_iqm_not_the_mean():
    """Four settings, one of them outlying: by the mean ria closes 40% of halfcheetah's gap, by the
    IQM over settings 10%, so the claim is inconclusive; the other way round it is judged."""
    settings = ("a", "b", "c", "d")
    returns = learned_returns()
    returns = returns[returns["env"] == "halfcheetah"]
    returns = returns.assign(setting=returns["setting"].map({"a": "a", "b": "b"}))
    extra = []
    for method, values in {"random": (-50,), "true_dynamics": (950, 950, 950)}.items():
        extra += returns_rows("halfcheetah", method, {seed: {"c": v, "d": v} for seed, v in enumerate(values)})
    # ria: 50 in a, b, c and 1250 in d: mean 350 (40%), IQM over settings 50 (10%)
    ria = {seed: dict(zip(settings, (50 + seed, 50 + seed, 50 + seed, 1250 + seed), strict=True)) for seed in range(3)}
    hpm = {seed: dict(zip(settings, (400 + seed, 400 + seed, 400 + seed, 400 + seed), strict=True))
           for seed in range(3)}
    rows = pd.concat([returns[returns["method"].isin(["random", "true_dynamics"])], pd.DataFrame(extra),
                      pd.DataFrame(returns_rows("halfcheetah", "ria", ria) + returns_rows("halfcheetah", "hpm", hpm))])
    summary = tables.returns_table(rows).set_index(["env", "method"])
    assert summary.loc[("halfcheetah", "ria"), "gap_closed"] == pytest.approx(0.1, abs=0.002)
    assert summary.loc[("halfcheetah", "ria"), "mean"] == pytest.approx(351)
    claim = verdicts_of(rows, three_seed_scores()).loc["hpm_beats_ria_returns"]
    assert claim["verdict"] == "inconclusive" and "ria did not learn the task: closes 10.1%" in claim["evidence"]
    # the outlier on the other side: ria's mean 50 lies under hpm's interval, its IQM clears the floor
    ria = {seed: dict(zip(settings, (300 + seed, 300 + seed, 300 + seed, -1450 + seed), strict=True))
           for seed in range(3)}
    rows = pd.concat([rows[rows["method"] != "ria"], pd.DataFrame(returns_rows("halfcheetah", "ria", ria))])
    evidence = verdicts_of(rows, three_seed_scores()).loc["hpm_beats_ria_returns", "evidence"]
    assert evidence.startswith("halfcheetah: hpm") and ": holds (the intervals are apart)" in evidence


def test_touching_intervals_are_inconclusive():
    returns = learned_returns()
    ria = (returns["env"] == "halfcheetah") & (returns["method"] == "ria")
    returns.loc[ria, "return"] = returns.loc[ria, "seed"].map({0: 300, 1: 280, 2: 290})  # top 300 = hpm's bottom
    claim = verdicts_of(returns, three_seed_scores()).loc["hpm_beats_ria_returns"]
    assert claim["verdict"] == "inconclusive" and "the 95% intervals overlap" in claim["evidence"]


def test_a_seed_that_missed_a_setting_is_not_counted():
    returns = learned_returns()
    partial = returns_rows("halfcheetah", "ria", {3: {"a": 5000}})  # a fourth seed with one of the two settings
    summary = tables.returns_table(pd.concat([returns, pd.DataFrame(partial)])).set_index(["env", "method"])
    assert summary.loc[("halfcheetah", "ria"), "seeds"] == 3
    assert summary.loc[("halfcheetah", "ria"), "mean"] == pytest.approx(201.67, abs=0.01)
    assert summary.loc[("halfcheetah", "ria"), "settings"] == 2
    two_complete = returns[~((returns["method"] == "ria") & (returns["seed"] == 2) & (returns["setting"] == "b"))]
    claims = verdicts_of(two_complete, three_seed_scores())
    assert "ria ran 2 seed(s), fewer than 3" in claims.loc["hpm_beats_ria_returns", "evidence"]
    missing_setting = returns[~((returns["method"] == "ria") & (returns["setting"] == "b"))]
    # no seed of ria has both settings: not a seed that missed one but tables of different settings
    with pytest.raises(ValueError, match=r"returns of ria in halfcheetah/test: no seed has returns in every setting "
                                         r"there \(a, b\): seed 0 lacks b; seed 1 lacks b; seed 2 lacks b"):
        tables.returns_table(missing_setting)
    stray = returns_rows("halfcheetah", "random", {0: {"c": -50}})  # one stray setting would drop every method
    with pytest.raises(ValueError, match=r"returns of hpm in halfcheetah/test: .*\(a, b, c\): seed 0 lacks c"):
        tables.returns_table(pd.concat([returns, pd.DataFrame(stray)]))
    ria = (returns["env"] == "halfcheetah") & (returns["method"] == "ria")
    crossed = returns[~(ria & (((returns["seed"] == 0) & (returns["setting"] == "b"))
                               | ((returns["seed"] > 0) & (returns["setting"] == "a"))))]
    with pytest.raises(ValueError, match="seed 0 lacks b; seed 1 lacks a; seed 2 lacks a"):  # together they cover both
        tables.returns_table(crossed)


def test_a_seed_scored_twice_counts_once_in_the_clustering_table():
    scores = known_scores({"hpm": (0.9, 0.7), "ria": (0.5, 0.6), "cadm": (0.3, 0.3), "tmcl": (0.0, 0.1)})
    table = tables.clustering_table(pd.concat([scores, scores])).set_index(["env", "method", "split"])
    assert table.loc[("pendulum", "hpm", "heldout"), "seeds"] == 2
    assert table.loc[("pendulum", "hpm", "heldout"), "ari"] == pytest.approx(0.8)
    claims = verdicts_of(learned_returns(), pd.concat([scores, scores, scores]))
    assert "ran 2 seed(s), fewer than 3" in claims.loc["hpm_clusters_best", "evidence"]


def test_an_env_without_every_method_is_named_in_the_clustering_evidence():
    scores = three_seed_scores()
    halfcheetah = scores[scores["method"].isin(["hpm", "ria"])].assign(env="halfcheetah")
    claim = verdicts_of(learned_returns(), pd.concat([scores, halfcheetah])).loc["hpm_clusters_best"]
    assert claim["verdict"] == "inconclusive"  # holds where all four ran, halfcheetah lacks two
    assert "holds against ria (the intervals are apart)" in claim["evidence"]
    assert claim["evidence"].endswith("not run: halfcheetah (no tmcl, cadm)")
    oracle_only = scores[scores["method"] == "hpm"].assign(env="ant", method="oracle")  # none of the four
    claim = verdicts_of(learned_returns(), pd.concat([scores, oracle_only])).loc["hpm_clusters_best"]
    assert claim["verdict"] == "holds" and "ant" not in claim["evidence"]


def test_a_gap_that_does_not_open_is_named_as_such():
    returns = learned_returns()
    true_dynamics = (returns["env"] == "halfcheetah") & (returns["method"] == "true_dynamics")
    returns.loc[true_dynamics, "return"] = -60  # below random actions' -50
    evidence = verdicts_of(returns, three_seed_scores()).loc["hpm_beats_ria_returns", "evidence"]
    assert "true_dynamics' returns are not above random actions'" in evidence


def test_gap_closed_is_computed_from_the_iqm_with_an_interval_over_seeds():
    settings = ("a", "b", "c", "d")
    rows = returns_rows("pendulum", "random", {0: dict(zip(settings, (-1000, -1000, -1000, -5000), strict=True))})
    rows += returns_rows("pendulum", "true_dynamics", {s: dict(zip(settings, (0, 0, 0, 8000), strict=True))
                                                       for s in range(3)})
    rows += returns_rows("pendulum", "oracle", {0: dict(zip(settings, (-500, -400, -600, 9000), strict=True)),
                                                1: dict(zip(settings, (-300, -300, -300, 9000), strict=True)),
                                                2: dict(zip(settings, (-700, -500, -600, 9000), strict=True))})
    summary = tables.returns_table(pd.DataFrame(rows)).set_index(["env", "method"])
    # IQM over settings (the middle two of four): random -1000, true_dynamics 0, oracle's setting
    # means -500, -400, -500, 9000 -> IQM -450: gap closed 55%, whatever the outlying setting d says
    assert summary.loc[("pendulum", "random"), "iqm"] == -1000
    assert summary.loc[("pendulum", "true_dynamics"), "iqm"] == 0
    assert summary.loc[("pendulum", "oracle"), "gap_closed"] == pytest.approx(0.55)
    low, high = summary.loc[("pendulum", "oracle"), ["gap_ci_low", "gap_ci_high"]]
    assert 0.35 <= low < 0.55 < high <= 0.7  # seeds' IQMs -450, -300, -600
    assert summary.loc[("pendulum", "true_dynamics"), "gap_closed"] == 1.0
    assert np.isnan(summary.loc[("pendulum", "random"), "gap_ci_low"])  # one seed: no interval
    shown = tables.returns_markdown(tables.returns_table(pd.DataFrame(rows))).set_index("method")
    assert shown.loc["oracle", "gap_closed"].startswith("55% [")


def test_the_returns_table_has_a_row_per_split_with_returns_test_first():
    returns = learned_returns()
    train = returns[returns["method"].isin(["hpm", "random"])].assign(split="heldout")
    summary = tables.returns_table(pd.concat([returns, train]))
    assert summary["split"].iloc[0] == "test" and set(summary["split"]) == {"test", "heldout"}
    assert set(summary.loc[summary["split"] == "heldout", "method"]) == {"hpm", "random"}
    assert len(tables.test_returns(summary)) == len(tables.returns_table(returns))
    only_random = returns[returns["method"] == "random"].assign(split="heldout")
    assert set(tables.returns_table(pd.concat([returns, only_random]))["split"]) == {"test"}


def test_float_noise_is_shown_as_zero(tmp_path):
    table = pd.DataFrame({"method": ["tmcl", "hpm"], "ami": [6.737e-16, 0.25]})
    tables.write_table(table, tmp_path, "clustering")
    assert "e-16" not in (tmp_path / "clustering.md").read_text()
    assert "e-16" not in (tmp_path / "clustering.tex").read_text()
    assert "6.737e-16" in (tmp_path / "clustering.csv").read_text()


@pytest.mark.parametrize("masses, legend", [([0.8, 1.2], True), ([0.75 + 0.05 * i for i in range(11)], False)])
def test_pca_figure_keys_few_settings_in_a_legend_and_a_grid_in_a_colour_bar(tmp_path, monkeypatch, masses, legend):
    """2 x 2 settings get a legend; the grid's 11 x 11 a colour bar from the first to the last setting."""
    settings = [f"mass{m:g}_damping{d:g}" for m in masses for d in masses]
    pca = pd.DataFrame([{"env": "halfcheetah", "method": method, "seed": 0, "split": split, "setting": s,
                         "trajectory": i, "timestep": 0, "pc1": float(i), "pc2": 0.0}
                        for method in figures.PCA_METHODS for split in ("heldout", "test")
                        for i, s in enumerate(settings)])
    drawn = []
    monkeypatch.setattr(figures, "save", lambda fig, stem: drawn.append(fig) or [])
    figures.pca_figure(pca, "halfcheetah", tmp_path / "pca_halfcheetah")
    last_panel = drawn[0].axes[len(figures.PCA_METHODS) - 1]
    assert (last_panel.get_legend() is not None) == legend
    if not legend:
        bar = last_panel.child_axes[0]
        labels = [t.get_text() for t in bar.get_yticklabels()]
        assert labels == [settings[0], settings[-1]] == ["mass0.75_damping0.75", "mass1.25_damping1.25"]


def test_a_pca_figure_of_an_env_without_embeddings_is_refused(tmp_path):
    pca = pd.DataFrame([{"env": "pendulum", "method": "hpm", "seed": 0, "split": "heldout", "setting": "mass1",
                         "trajectory": 0, "timestep": 0, "pc1": 0.0, "pc2": 0.0}])
    with pytest.raises(ValueError, match="env 'hopper' has no embeddings"):
        figures.pca_figure(pca, "hopper", tmp_path / "pca_hopper")


def test_figure5_variants_come_from_the_method_table_by_option():
    assert ABLATIONS == {"top_k": {"3": "hpm", "1": "hpm_k1", "2": "hpm_k2", "4": "hpm_k4", "5": "hpm_k5"},
                         "similarity": {"cde": "hpm", "euclidean": "hpm_euclidean"}}
    config = load_config(REPO / "config.yaml")
    config["method_table"] = {
        "hpm": {"kind": "hpm"},
        "two_prototypes": {"kind": "hpm", "top_k": 2, "envs": ["pendulum"]},  # by option, not by name
        "k3": {"kind": "hpm", "top_k": 3},  # the paper's hpm already stands for k = 3
        "two_changes": {"kind": "hpm", "top_k": 4, "similarity": "euclidean"},  # not a one-option variant
        "other_beta": {"kind": "hpm", "beta": 0.3},
        "ria": {"kind": "ria"},
    }
    assert pipeline.ablation_variants(config) == {"top_k": {"3": "hpm", "2": "two_prototypes"},
                                                  "similarity": {"cde": "hpm"}}
    del config["method_table"]["hpm"]
    assert pipeline.ablation_variants(config) == {"top_k": {}, "similarity": {}}


def test_report_cli_writes_every_table_and_figure(tmp_path):
    returns, scores = known_returns(), known_scores()
    prediction = pd.DataFrame([{"env": env, "method": m, "seed": s, "split": split, "setting": "a", "horizon": h,
                                "mse": 0.1 * h, "mse_normalized": 0.2 * h, "starts": 10}
                               for env in ("pendulum", "halfcheetah") for m in ("hpm", "ria") for s in (0, 1)
                               for split in ("heldout", "test") for h in (1, 5)])
    pca = pd.DataFrame([{"env": env, "method": m, "seed": 0, "split": split, "setting": f"mass{f}",
                         "trajectory": 0, "timestep": t, "pc1": f + 0.01 * t, "pc2": -f}
                        for env in ("pendulum", "halfcheetah") for m in ("hpm", "ria") for split in ("heldout", "test")
                        for f in (0.5, 1.5) for t in range(5)])
    paths = {}
    for name, table in (("returns", returns), ("prediction", prediction), ("clustering", scores), ("pca", pca)):
        paths[name] = tmp_path / f"{name}.csv"
        table.to_csv(paths[name], index=False)
    log_path = tmp_path / "results/runs/pendulum/hpm/seed0/log.csv"
    log_path.parent.mkdir(parents=True)
    pd.DataFrame({"iteration": [0, 1, 2], "train_return": [np.nan, -500, -300]}).to_csv(log_path, index=False)
    out_tables, out_figures = tmp_path / "tables", tmp_path / "figures"
    assert main(["report", "--returns", str(paths["returns"]), "--prediction", str(paths["prediction"]),
                 "--clustering", str(paths["clustering"]), "--pca", str(paths["pca"]), "--logs", str(log_path),
                 "--envs", "pendulum", "halfcheetah", "--ablations", pipeline.as_json(ABLATIONS),
                 "--tables", str(out_tables), "--figures", str(out_figures)]) == 0
    for name in ("clustering", "returns", "returns_by_setting", "prediction", "paper_vs_measured", "table3", "claims"):
        assert (out_tables / f"{name}.csv").stat().st_size > 0 and (out_tables / f"{name}.md").stat().st_size > 0
    assert "0.800 [" in (out_tables / "clustering.md").read_text()
    assert (out_tables / "clustering.tex").read_text().startswith("\\begin{tabular}")
    for name in ("pca_pendulum", "pca_halfcheetah", "returns", "ablations", "prediction", "learning_curves"):
        for suffix in (".png", ".pdf"):
            assert (out_figures / f"{name}{suffix}").stat().st_size > 1000, name
    # the same inputs give byte-identical tables (seeded intervals)
    first = (out_tables / "clustering.csv").read_bytes()
    main(["report", "--returns", str(paths["returns"]), "--prediction", str(paths["prediction"]),
          "--clustering", str(paths["clustering"]), "--pca", str(paths["pca"]), "--logs", str(log_path),
          "--envs", "pendulum", "--tables", str(out_tables), "--figures", str(out_figures)])
    assert (out_tables / "clustering.csv").read_bytes() == first


def test_a_report_without_any_learned_z_writes_every_table(tmp_path):
    """vanilla and true_dynamics alone (no method with an embedding): no clustering or PCA files."""
    returns = learned_returns()
    returns = returns[returns["method"].isin(["random", "true_dynamics", "hpm"])].replace({"hpm": "vanilla"})
    returns.to_csv(tmp_path / "returns.csv", index=False)
    pd.DataFrame([{"env": "halfcheetah", "method": "vanilla", "seed": 0, "split": "test", "setting": "a", "horizon": 1,
                   "mse": 0.1, "mse_normalized": 0.2, "starts": 10}]).to_csv(tmp_path / "prediction.csv", index=False)
    log_path = tmp_path / "results/runs/halfcheetah/vanilla/seed0/log.csv"
    log_path.parent.mkdir(parents=True)
    pd.DataFrame({"iteration": [0, 1], "train_return": [np.nan, 50.0]}).to_csv(log_path, index=False)
    assert main(["report", "--returns", str(tmp_path / "returns.csv"), "--prediction", str(tmp_path / "prediction.csv"),
                 "--clustering", "--pca", "--logs", str(log_path), "--envs", "--tables", str(tmp_path / "tables"),
                 "--figures", str(tmp_path / "figures")]) == 0
    claims = pd.read_csv(tmp_path / "tables/claims.csv").set_index("claim")
    assert claims.loc["hpm_clusters_best", "verdict"] == "not run"
    assert "not run / 0.971" in (tmp_path / "tables/table3.md").read_text()
    assert (tmp_path / "figures/returns.png").stat().st_size > 1000


def test_logs_need_run_directory_paths(tmp_path):
    path = tmp_path / "log.csv"
    pd.DataFrame({"iteration": [0]}).to_csv(path, index=False)
    with pytest.raises(ValueError, match="not a results/runs"):
        figures.read_logs([path])


def test_returns_figure_draws_intervals_only_where_seeds_give_one(monkeypatch, tmp_path):
    drawn = []
    monkeypatch.setattr(figures, "save", lambda fig, stem: drawn.append(fig) or [])
    summary = pd.DataFrame([
        {"env": "halfcheetah", "method": "random", "mean": -50.0, "ci_low": np.nan, "ci_high": np.nan, "seeds": 1,
         "gap_closed": 0.0},
        {"env": "halfcheetah", "method": "vanilla", "mean": 100.0, "ci_low": 80.0, "ci_high": 130.0, "seeds": 3,
         "gap_closed": 0.2},
        {"env": "halfcheetah", "method": "hpm", "mean": 120.0, "ci_low": np.nan, "ci_high": np.nan, "seeds": 1,
         "gap_closed": 0.25},
        {"env": "halfcheetah", "method": "true_dynamics", "mean": 5000.0, "ci_low": np.nan, "ci_high": np.nan,
         "seeds": 1, "gap_closed": 1.0},
    ])
    figures.returns_figure(summary, tmp_path / "returns")
    (ax,) = drawn[0].axes
    labels = {t.get_text().split("\n")[0]: t.get_text() for t in ax.get_xticklabels()}
    assert labels["hpm"] == "hpm\n25%\n1 seed" and labels["vanilla"] == "vanilla\n20%"
    # one error bar, vanilla's, from 80 to 130; hpm's bar has none
    (bars,) = [c for c in ax.containers if type(c).__name__ == "ErrorbarContainer"]
    (segments,) = [line.get_segments() for line in bars.lines[2]]
    assert len(segments) == 1 and np.allclose(np.asarray(segments[0])[:, 1], [80.0, 130.0])
    # true_dynamics, off scale with one seed, is written without an interval
    (text,) = [t.get_text() for t in ax.texts]
    assert text == "5000\noff scale"
    import matplotlib.pyplot as plt
    plt.close(drawn[0])


def test_a_figure_without_rows_says_why_instead_of_failing(monkeypatch, tmp_path):
    """A run set with returns in the training settings only (evaluation.return_splits: [heldout]),
    or with no prediction errors or logs, still gets every figure, each saying what it lacks."""
    drawn = []
    monkeypatch.setattr(figures, "save", lambda fig, stem: drawn.append(fig) or [])
    no_test = tables.test_returns(tables.returns_table(learned_returns().assign(split="heldout")))
    no_prediction = tables.prediction_table(pd.DataFrame(columns=["env", "method", "seed", "split", "horizon",
                                                                  "mse_normalized"]))
    assert no_test.empty and no_prediction.empty
    figures.returns_figure(no_test, tmp_path / "returns")
    figures.prediction_figure(no_prediction, tmp_path / "prediction")
    figures.learning_curves_figure(pd.DataFrame(), tmp_path / "learning_curves")
    said = [[t.get_text() for t in fig.axes[0].texts] for fig in drawn]
    assert said == [["no returns in the test settings\n(evaluation.return_splits)"],
                    ["no prediction errors\n(no run learns a model)"], ["no training logs"]]
    import matplotlib.pyplot as plt
    for fig in drawn:
        plt.close(fig)


@pytest.mark.parametrize("true_dynamics_mean, clipped", [(5000.0, True), (150.0, False)])
def test_returns_figure_keeps_the_learned_methods_readable(true_dynamics_mean, clipped):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    methods = ["vanilla", "true_dynamics", "hpm"]
    means = np.array([10.0, true_dynamics_mean, 60.0])
    spread = np.array([5.0, 0.5 * true_dynamics_mean, 5.0])
    ax.bar(range(3), means)
    figures._keep_learned_methods_readable(ax, methods, means, spread, spread, np.array([-50.0]))
    texts = [t.get_text() for t in ax.texts]
    if clipped:  # the axis spans random actions (-50) to hpm's 65, and says what true_dynamics is
        assert -80 < ax.get_ylim()[0] < -50 and 65 < ax.get_ylim()[1] < 100
        assert texts and "5000" in texts[0] and "off scale" in texts[0]
    else:  # comparable: matplotlib's own limits, nothing written
        assert ax.get_ylim()[1] > true_dynamics_mean and not texts
    plt.close(fig)


def test_the_report_landing_page_reads_the_tables_the_report_writes():
    """workflow.rst cannot import hpm.artifacts: its table paths are checked against it here."""
    page = (REPO / "workflow" / "report" / "workflow.rst").read_text()
    files = re.findall(r":file: (\S+)", page)
    # the rounded copies (the .md's cells), not the full-precision CSVs
    assert files == [f"{artifacts.TABLES}/claims.shown.csv", f"{artifacts.TABLES}/paper_vs_measured.shown.csv"]
    assert all("shown.csv" in artifacts.REPORT_TABLES[Path(f).name.split(".")[0]] for f in files)
