add_library(semform_nurbs STATIC
  src/knot_vector.cpp
  src/basis.cpp
  src/fit_internal.cpp
  src/curve.cpp
  src/surface.cpp
  src/interpolation.cpp
  src/primitives.cpp
  src/continuity.cpp
  src/brep.cpp
  src/construction.cpp
  src/tessellation.cpp
  src/mesh_io.cpp
  src/projection.cpp
  src/blend.cpp
  src/suggest.cpp
  src/progress.cpp
)
add_library(semform::nurbs ALIAS semform_nurbs)
semform_numeric_sources(src/knot_vector.cpp src/basis.cpp src/fit_internal.cpp src/curve.cpp src/surface.cpp
                        src/interpolation.cpp src/primitives.cpp src/continuity.cpp src/brep.cpp src/construction.cpp
                        src/tessellation.cpp src/projection.cpp src/blend.cpp)
target_include_directories(semform_nurbs PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(semform_nurbs PUBLIC Eigen3::Eigen PRIVATE semform_build_flags)
set_target_properties(semform_nurbs PROPERTIES EXPORT_NAME nurbs)
semform_install_library(semform_nurbs ${CMAKE_CURRENT_SOURCE_DIR}/include)
