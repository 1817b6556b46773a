"""plungerjax's benchmarks: `python -m benchmarks [--quick]` runs them (see __main__.py)."""
