# PCL, found once for the whole build and wrapped in one imported target, tilam::pcl. Only the benchmark peers
# (app/bench_peers) and the tests that use PCL as an oracle link it: no library and neither `tilam` nor
# `tilam-inspector` does. find_package(PCL) also loads VTK's configuration, whose MPI part needs the C
# language (see project()).
find_package(PCL 1.13 REQUIRED COMPONENTS common io filters registration)
add_library(tilam::pcl INTERFACE IMPORTED GLOBAL)
target_include_directories(tilam::pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
target_compile_definitions(tilam::pcl INTERFACE ${PCL_DEFINITIONS})
target_link_libraries(tilam::pcl INTERFACE ${PCL_LIBRARIES})
