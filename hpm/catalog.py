"""What each env and method kind is, declared without torch, MuJoCo or gymnasium.

Snakemake reads this while it parses the workflow, and on a cluster every job parses the
workflow twice (the batch job and its job step), so these facts stay import-light. The env
classes (hpm.envs) and method classes (hpm.methods) take their parameters, traits and
options from here by name; tests/test_catalog.py checks that the two sides agree.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

# A method's name (a method_table key) is a path part and a Snakemake wildcard: these characters only.
METHOD_NAME_PATTERN = r"[A-Za-z0-9_-]+"

# The scale factors a setting of each env must give, in the order the env applies them.
ENV_PARAMETERS: dict[str, tuple[str, ...]] = {
    "pendulum": ("mass", "length"),
    "halfcheetah": ("mass", "damping"),
    "swimmer": ("mass", "damping"),
    "ant": ("mass",),
    "slim_humanoid": ("mass", "damping"),
    "hopper": ("mass",),
}
ENV_NAMES = tuple(ENV_PARAMETERS)


def check_env_name(env: str) -> str:
    """`env` if it is one of ENV_NAMES; a KeyError naming the known envs if not."""
    if env not in ENV_PARAMETERS:
        raise KeyError(f"unknown env {env!r}; known envs: {', '.join(ENV_NAMES)}")
    return env


def env_parameters(env: str) -> tuple[str, ...]:
    return ENV_PARAMETERS[check_env_name(env)]


# What the planner rolls candidate actions out in (hpm.planning.mpc.objective_factory): a learned
# world model, or the env's true dynamics (the true_dynamics reference, which learns nothing).
PLANNER_BACKENDS = ("model", "simulator")


@dataclass(frozen=True)
class MethodKind:
    planner: str = "model"      # a planner backend; a "simulator" kind has no class, model or training
    has_embedding: bool = True  # a learned z worth clustering
    options: Mapping[str, Any] = field(default_factory=dict)  # every option the kind takes, with its default

    def __post_init__(self):
        if self.planner not in PLANNER_BACKENDS:
            raise ValueError(f"planner {self.planner!r} is not one of {', '.join(PLANNER_BACKENDS)}")
        object.__setattr__(self, "options", MappingProxyType(dict(self.options)))  # read-only: classes share it

    @property
    def learns_model(self) -> bool:
        return self.planner == "model"


# The context encoder's options (docs/upstream.md, "Models": 256-128-64 ReLU -> 10).
_ENCODER = {"context_dim": 10, "encoder_hidden": [256, 128, 64]}
_CADM = {**_ENCODER, "backward_weight": 0.5}

# In the order tables and figures list them.
KINDS: dict[str, MethodKind] = {
    "vanilla": MethodKind(has_embedding=False),
    "oracle": MethodKind(),
    "true_dynamics": MethodKind(planner="simulator", has_embedding=False),
    "context": MethodKind(options=_ENCODER),
    "tmcl": MethodKind(options={
        **_ENCODER,
        "heads": 3,
        "warmup_iterations": 3,  # iterations in which every head learns every segment
        "head_choice": "loss",   # loss | upstream: how planning picks a head (docs/methods.md, TMCL)
    }),
    "cadm": MethodKind(options=_CADM),
    "ria": MethodKind(options={
        **_CADM,
        "relation_hidden": [],          # RIA's head: one linear layer on [z_m, z_r]
        "tau": 0.6,
        "relation_weight": 1.0,
        "intervention_weight": 1.0,
        "relation_samples": 64,         # z per step in the pairwise terms (direct effect: M x N rows, with gradients)
        "intervention_samples": 32,
        "pairwise_terms": "project",    # project | upstream: how the pairwise terms are scaled (docs/methods.md, RIA)
    }),
    "hpm": MethodKind(options={
        **_ENCODER,
        "relation_hidden": [64],        # the relational head h: an MLP on [z, c] (section 4.1)
        "top_k": 3,                     # trajectory prototypes merged into an environment prototype (section 4.1)
        "similarity": "cde",            # cde (Eq. 2) or euclidean (the ablation of Figure 5)
        "beta": 0.6,                    # w = exp(-d / beta), d in units of its std over the batch
        "relation_weight": 1.0,         # weight of each of the three relational terms
        "prototype_prediction_weight": 1.0,  # Eq. 4 with the prototypes as z
        "relation_samples": 128,        # z per step in the relational terms
        "intervention_samples": 32,     # (s, a) pairs the direct effect averages over
        "similarity_refresh": 1,        # steps between recomputations of the prototypes' similarities
    }),
}


# The type of every option above, as a JSON-schema fragment ("#/$defs/..." refer to the config
# schema's definitions): hpm.config builds each kind's block of the config schema from KINDS and these.
OPTION_TYPES: dict[str, dict[str, Any]] = {
    "context_dim": {"description": "size of z", "$ref": "#/$defs/positive_int"},
    "encoder_hidden": {"description": "the context encoder's hidden sizes", "type": "array", "minItems": 1,
                       "items": {"$ref": "#/$defs/positive_int"}},
    "relation_hidden": {"description": "relational head's hidden sizes; [] is linear", "type": "array",
                        "items": {"$ref": "#/$defs/positive_int"}},
    "top_k": {"description": "hpm: trajectory prototypes per environment prototype (Eq. 1)",
              "$ref": "#/$defs/positive_int"},
    "similarity": {"description": "hpm: prototype distance", "enum": ["cde", "euclidean"]},
    "beta": {"description": "hpm: w = exp(-d / beta)", "type": "number", "exclusiveMinimum": 0},
    "tau": {"description": "ria: w = exp(-d / tau)", "type": "number", "exclusiveMinimum": 0},
    "relation_weight": {"type": "number", "minimum": 0},
    "prototype_prediction_weight": {"type": "number", "minimum": 0},
    "intervention_weight": {"type": "number", "minimum": 0},
    "backward_weight": {"type": "number", "minimum": 0},
    "relation_samples": {"description": "z per step in the pairwise terms", "type": "integer", "minimum": 2},
    "intervention_samples": {"description": "(s, a) pairs the direct effect averages over",
                             "$ref": "#/$defs/positive_int"},
    "similarity_refresh": {"description": "hpm: steps between recomputations of the prototypes' similarity weights",
                           "$ref": "#/$defs/positive_int"},
    "pairwise_terms": {"description": "ria: the pairwise terms' scaling, this project's or RIA's code's",
                       "enum": ["project", "upstream"]},
    "heads": {"description": "tmcl: prediction heads", "type": "integer", "minimum": 2},
    "head_choice": {"description": "tmcl: one head for all members by the summed loss, or each member's by its "
                                   "squared error (T-MCL's code)", "enum": ["loss", "upstream"]},
    "warmup_iterations": {"description": "tmcl: iterations that train every head", "type": "integer", "minimum": 0},
}


# Options that came after runs were recorded, with the value those runs computed with: at that
# value an option is left out of a run's spec (run_options), so the recorded runs' specs and
# fingerprints stay what they were; the method reads the catalog default in its place.
# Each value must stay its kind's catalog default (tested): a changed default would load the
# recorded runs, whose specs lack the option, with the new value.
LATER_OPTION_DEFAULTS: dict[tuple[str, str], Any] = {("ria", "pairwise_terms"): "project",
                                                     ("tmcl", "head_choice"): "loss"}


def run_options(kind: str, entry: Mapping[str, Any]) -> dict[str, Any]:
    """A method-table entry's options with every default resolved (so a run's fingerprint
    changes with a catalog default, not with whether config.yaml writes a default out), less
    the later options at their recorded value."""
    options = {**method_kind(kind).options, **entry}
    return {name: value for name, value in options.items()
            if (kind, name) not in LATER_OPTION_DEFAULTS or LATER_OPTION_DEFAULTS[kind, name] != value}


# The keys of a method_table entry beside its kind and options: where and for which seeds the
# entry runs, which only the workflow reads (never a model's option, never in a run's spec).
WORKFLOW_ENTRY_KEYS = ("envs", "seeds")


# The label of uniform random actions' returns in the returns tables and figures (not a method
# kind: the collect stage's random-action episodes, the lower end of the gap closed).
RANDOM = "random"

# The method-table entries the paper compares (Table 3, Figure 3), in its tables' order.
PAPER_METHODS = ("tmcl", "cadm", "ria", "hpm")


def method_kind(kind: str) -> MethodKind:
    try:
        return KINDS[kind]
    except KeyError:
        raise ValueError(f"unknown method kind {kind!r}; known kinds: {', '.join(KINDS)}") from None
