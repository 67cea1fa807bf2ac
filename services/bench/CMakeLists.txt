# meshsense-bench: Google Benchmark; names are fixed by CONTRACTS.md.
meshsense_executable(meshsense-bench
  SOURCES bench_models.cc
  DEPS meshsense::models benchmark::benchmark benchmark::benchmark_main)
