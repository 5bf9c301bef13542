# benchmarks: worker
