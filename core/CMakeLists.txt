# tilam::core -- data model and algorithms. Eigen and the standard library only: no Qt, VTK or PCL
# (tests/core/layering checks this).
set(core_sources
  src/format.cpp
  src/ground/ground_filter.cpp
  src/ground/ground_split.cpp
  src/ground/map_ground.cpp
  src/localization/ekf.cpp
  src/localization/initial_search.cpp
  src/localization/smoother.cpp
  src/pipeline/evaluation.cpp
  src/pipeline/map_builder.cpp
  src/pipeline/map_util.cpp
  src/pipeline/pipeline.cpp
  src/pipeline/report.cpp
  src/pipeline/run_observability.cpp
  src/pipeline/terrain_profile.cpp
  src/point_cloud.cpp
  src/registration/kdtree.cpp
  src/registration/local_geometry.cpp
  src/registration/registration.cpp
  src/registration/registration_settings.cpp
  src/registration/voxel_grid.cpp
  src/robot.cpp
  src/rotation.cpp
  src/scan.cpp
  src/session.cpp
  src/terrain/local_fit.cpp
  src/terrain/observability.cpp
  src/terrain/paper_terrain_model.cpp
  src/terrain/surface_terrain_model.cpp
  src/terrain/terrain_mesh.cpp
  src/trajectory.cpp
)
if(TILAM_FUZZ)
  set(core_sources ${TILAM_FUZZ_CORE_SOURCES})  # what the fuzzed readers link (tests/fuzz/FuzzFlags.cmake)
endif()
tilam_library(core SOURCES ${core_sources})
target_link_libraries(tilam_core PUBLIC Eigen3::Eigen PRIVATE TBB::tbb Threads::Threads)
