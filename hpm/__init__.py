"""hpm-repro: a reproduction of Hierarchical Prototypes for unsupervised dynamics generalization (HPM)."""

__version__ = "0.1.0"
