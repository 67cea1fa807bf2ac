# common/: the math (models, estimation, planning, protocol codecs: Eigen and Ceres only, no DDS,
# no I/O) and the middleware helpers (util, io, dds, service).
add_subdirectory(util)
add_subdirectory(models)
add_subdirectory(estimation)
add_subdirectory(planning)
add_subdirectory(protocol)
add_subdirectory(receiver)
add_subdirectory(mesh)
add_subdirectory(netns)
add_subdirectory(io)
add_subdirectory(autopilot)
add_subdirectory(dds)
add_subdirectory(service)
