# benchmarks: sched
