# meshsense-bench: Google Benchmark; names are fixed by CONTRACTS.md.
meshsense_executable(meshsense-bench
  SOURCES bench_models.cc bench_planning.cc bench_estimation.cc
  DEPS meshsense::models meshsense::estimation meshsense::planning benchmark::benchmark benchmark::benchmark_main)
