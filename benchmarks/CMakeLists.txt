# benchmarks: Google Benchmark programs, one per hot path
