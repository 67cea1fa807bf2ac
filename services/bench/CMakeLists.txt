# meshsense-bench: Google Benchmark; names are fixed by docs/contracts.md.
meshsense_executable(meshsense-bench
  SOURCES bench_models.cc bench_planning.cc bench_estimation.cc bench_mcap.cc bench_fusion.cc
  DEPS meshsense::models meshsense::estimation meshsense::planning meshsense::record_core
       meshsense::fusion_core
       meshsense::msg meshsense::idl_text benchmark::benchmark benchmark::benchmark_main)
