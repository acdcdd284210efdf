# semform::validity — the operation pipeline, checks, exact confirmation and recovery.
find_package(CGAL REQUIRED)
find_package(TBB REQUIRED)

# The stages that need no geometry (document_check.h) and the report: kernel/
# and nurbs/ only, so that the executable's own part (apps/) links them
# without the voxel engine.
add_library(semform_validity_core STATIC
  src/document_check.cpp
  src/report.cpp
)
add_library(semform::validity_core ALIAS semform_validity_core)
target_include_directories(semform_validity_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(semform_validity_core PUBLIC semform::kernel PRIVATE nlohmann_json::nlohmann_json semform_build_flags)
set_target_properties(semform_validity_core PROPERTIES EXPORT_NAME validity_core)
install(TARGETS semform_validity_core EXPORT semformTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}) # headers: with semform_validity

add_library(semform_validity STATIC
  src/exact_solid.cpp
  src/exact_csg.cpp
  src/checker.cpp
  src/check_run.cpp
  src/material_oracle.cpp
  src/class_checks.cpp
  src/face_regions.cpp
  src/boundary_status.cpp
  src/volume_clearance.cpp
  src/closure.cpp
  src/disconnection.cpp
  src/splitting.cpp
  src/geometric.cpp
  src/pipeline.cpp
  src/class_validation.cpp
)
add_library(semform::validity ALIAS semform_validity)
semform_library_heavy_sources(src/exact_solid.cpp src/exact_csg.cpp) # CGAL's exact kernel and Nef polyhedra
target_include_directories(semform_validity PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(semform_validity PUBLIC semform::validity_core semform::kernel semform::cells
                      PRIVATE CGAL::CGAL TBB::tbb nlohmann_json::nlohmann_json semform_build_flags)
set_target_properties(semform_validity PROPERTIES EXPORT_NAME validity)
semform_install_library(semform_validity ${CMAKE_CURRENT_SOURCE_DIR}/include)
