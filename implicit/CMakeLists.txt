# semform::implicit — B-reps sampled into OpenVDB level sets (SDF + face-id
# grids on one shared transform), level-set measures. OpenVDB stays inside
# src/: no public header includes it.
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
find_package(OpenVDB REQUIRED)
find_package(TBB REQUIRED)

add_library(semform_implicit STATIC
  src/level_set.cpp
  src/occupancy.cpp
  src/memory.cpp
)
add_library(semform::implicit ALIAS semform_implicit)
semform_library_heavy_sources(src/level_set.cpp) # OpenVDB
semform_numeric_sources(src/occupancy.cpp src/memory.cpp)
target_include_directories(semform_implicit PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include> PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(semform_implicit PUBLIC semform::nurbs PRIVATE OpenVDB::openvdb TBB::tbb semform_build_flags)
set_target_properties(semform_implicit PROPERTIES EXPORT_NAME implicit)
# The sampled features' OpenVDB-typed internals (level_set_internal.h,
# occupancy.h), for the modules built on them (cells) and their benchmarks:
# a named build-only target instead of implicit/src on their include paths.
add_library(semform_implicit_internal INTERFACE)
target_include_directories(semform_implicit_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(semform_implicit_internal INTERFACE semform_implicit OpenVDB::openvdb)
semform_install_library(semform_implicit ${CMAKE_CURRENT_SOURCE_DIR}/include)
