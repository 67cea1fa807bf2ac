# Experiment set-ups of the lab (the thesis's chapters 3, 5 and 6 reproduced): linked by
# meshsense-lab, meshsense-bench and tests only, never by a flight service (docs/architecture.md).
meshsense_library(lab
  SOURCES filter_experiment.cc planning_experiments.cc loop_experiments.cc
  PUBLIC_DEPS meshsense::estimation meshsense::planning meshsense::planning_sim)
