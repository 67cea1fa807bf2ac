# Estimation core (issue 3): EKF, UKF, particle filter, bearings-only filters, Ceres batch smoother,
# consistency and Cramer-Rao bounds, measurement simulator. Eigen and Ceres only: no DDS, no I/O.
meshsense_library(estimation
  SOURCES estimator.cc ekf.cc ukf.cc pf.cc bearings.cc batch.cc batch_cost.cc batch_covariance.cc batch_starts.cc consistency.cc simulate.cc
          gaussian_sum.cc
  PUBLIC_DEPS meshsense::models Eigen3::Eigen Ceres::ceres)

meshsense_test(estimation_test
  SOURCES test/filters_test.cc test/batch_test.cc test/consistency_test.cc test/simulate_test.cc
          test/bearings_test.cc test/gaussian_sum_test.cc test/pf_test.cc
  DEPS meshsense::estimation meshsense::lab
  LABELS unit)
