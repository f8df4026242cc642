"""Benchmarks as library code: each module measures one part and returns a dict (the CLI prints it)."""
