"""What the paper reports, as data: Table 3 (clustering of z) and its claims in words.
Numbers from the paper's Table 3 (docs/upstream.md, "The HPM paper's own numbers and gaps")."""

from __future__ import annotations

import pandas as pd

from hpm import catalog

_TABLE3 = {  # env -> metric -> (TMCL, CaDM, RIA, HPM)
    "halfcheetah": {"ari": (0.006, 0.128, 0.212, 0.570), "ami": (0.058, 0.175, 0.333, 0.681),
                    "v_measure": (0.06, 0.176, 0.314, 0.680)},
    "pendulum": {"ari": (0.060, 0.471, 0.754, 0.971), "ami": (0.054, 0.529, 0.838, 0.967),
                 "v_measure": (0.051, 0.531, 0.724, 0.975)},
    "slim_humanoid": {"ari": (0.001, 0.139, 0.212, 0.472), "ami": (0.004, 0.121, 0.245, 0.613),
                      "v_measure": (0.004, 0.139, 0.213, 0.612)},
    "swimmer": {"ari": (0.052, 0.583, 0.586, 0.615), "ami": (0.052, 0.582, 0.597, 0.638),
                "v_measure": (0.012, 0.528, 0.595, 0.637)},
}
TABLE3_METHODS = catalog.PAPER_METHODS
# The split our Table 3 numbers are set beside the paper's: held-out episodes of the training
# settings, the split they fit (docs/results.md).
TABLE3_SPLIT = "heldout"
BASELINES = tuple(m for m in TABLE3_METHODS if m != "hpm")


def table3() -> pd.DataFrame:
    """Long form: env, method, metric, paper."""
    return pd.DataFrame([{"env": env, "method": method, "metric": metric, "paper": value}
                         for env, metrics in _TABLE3.items() for metric, values in metrics.items()
                         for method, value in zip(TABLE3_METHODS, values, strict=True)])


CLAIMS = {
    "hpm_beats_ria_returns": "HPM's test return beats RIA's in Ant and HalfCheetah (the paper: by about 20%)",
    "hpm_beats_baselines_returns": "HPM's test return beats every baseline's (TMCL, CaDM, RIA) in Ant, HalfCheetah "
                                   "and Pendulum (the paper: significantly better)",
    "hpm_clusters_best": "HPM's z cluster better (ARI, held-out episodes of the training settings) than every "
                         "baseline's (TMCL, CaDM, RIA)",
    "k_above_1_beats_k1": "Every k > 1 gives a higher pendulum test return than k = 1 (Figure 5, left)",
    "cde_beats_euclidean": "CDE similarity gives higher test returns than Euclidean, pendulum and halfcheetah "
                           "(Figure 5)",
}
# The values of k (trajectory prototypes per environment prototype) Figure 5 compares; "every
# k > 1" is each of the others against k = 1.
FIGURE5_TOP_K = (1, 2, 3, 4, 5)
# The methods a returns claim sets against each other (better, other), in the paper's words above.
CLAIM_METHODS = {"hpm_beats_ria_returns": ("hpm", "ria")}
# The envs each claim is judged in (the paper's words above).
CLAIM_ENVS = {
    "hpm_beats_ria_returns": ("ant", "halfcheetah"),
    "hpm_beats_baselines_returns": ("ant", "halfcheetah", "pendulum"),
    "k_above_1_beats_k1": ("pendulum",),
    "cde_beats_euclidean": ("pendulum", "halfcheetah"),
}
