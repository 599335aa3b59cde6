# Google Benchmark programs
