"""Across runs: the paper's tables and figures from the evaluation stages' CSV files."""
