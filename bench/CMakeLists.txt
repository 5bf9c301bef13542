# Benchmarks: run by hand, print their figures (see docs/benchmarks.md).
