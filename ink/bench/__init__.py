"""Benchmarks that print tables against the paper's figures (``python -m ink.bench ...``)."""
