# semform::cells — the cellular model built from labelled volume regions.
list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
find_package(OpenVDB REQUIRED)
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED) # legend text in render.cpp (text.cpp)
find_package(OpenEXR REQUIRED CONFIG)
find_package(CGAL REQUIRED) # box intersection of triangle boxes (shared_volume.cpp, clearance.cpp)

add_library(semform_cells STATIC
  src/cellular_model.cpp
  src/overlaps.cpp
  src/shared_volume.cpp
  src/clearance.cpp
  src/export.cpp
  src/nanovdb_export.cpp
  src/render.cpp
  src/colours.cpp
  src/text.cpp
  src/sampling.cpp
  src/volume_mesh.cpp
  src/volume_mesh_io.cpp
)
add_library(semform::cells ALIAS semform_cells)
# OpenVDB, most of what they compile (shared_volume.cpp and clearance.cpp use only
# CGAL's box intersection: instrumented).
semform_library_heavy_sources(src/cellular_model.cpp src/export.cpp src/nanovdb_export.cpp src/render.cpp
                               src/volume_mesh.cpp) # CGAL's Mesh_3
semform_numeric_sources(src/overlaps.cpp src/shared_volume.cpp src/clearance.cpp)
target_include_directories(semform_cells PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(semform_cells PUBLIC semform::implicit semform::kernel PRIVATE $<BUILD_INTERFACE:semform_implicit_internal> OpenVDB::openvdb CGAL::CGAL PNG::PNG Freetype::Freetype OpenEXR::OpenEXR nlohmann_json::nlohmann_json semform_build_flags)
set_target_properties(semform_cells PROPERTIES EXPORT_NAME cells)
semform_install_library(semform_cells ${CMAKE_CURRENT_SOURCE_DIR}/include)
