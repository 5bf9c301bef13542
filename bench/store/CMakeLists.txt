# benchmarks: store
