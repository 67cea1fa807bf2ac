# Mesh link monitoring math: delivery from heartbeat gaps, the online link-model fit,
# B.A.T.M.A.N.-adv originator tables, the emulated mesh's routing. No DDS, no I/O.
meshsense_library(mesh
  SOURCES link_fit.cc delivery.cc batman.cc routing.cc
  PUBLIC_DEPS meshsense::models Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres)

meshsense_test(mesh_test
  SOURCES test/link_fit_test.cc test/delivery_test.cc test/batman_test.cc test/routing_test.cc
  DEPS meshsense::mesh
  LABELS unit)
