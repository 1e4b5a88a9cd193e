"""Batch benchmarks (`owlsplan bench`): instance x planner x encoding cells, contained, logged, reported."""
