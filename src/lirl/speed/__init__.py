"""Benchmarks that print figures (never timed assertions): see docs/benchmarks.md."""
