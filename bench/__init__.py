"""Benchmarks of speed and cost (not tests): ``python -m bench.NAME --help``; figures in docs/performance.md."""
