# semform::kernel — feature classes, definition-point solver, feature model,
# and the strict JSON document reader every semform file goes through.
find_package(TBB REQUIRED)
add_library(semform_kernel STATIC
  src/json_reader.cpp
  src/json_writer.cpp
  src/expression.cpp
  src/point_solver.cpp
  src/feature_class.cpp
  src/model_document.cpp
  src/feature_model.cpp
)
add_library(semform::kernel ALIAS semform_kernel)
semform_numeric_sources(src/point_solver.cpp)
target_include_directories(semform_kernel PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(semform_kernel PUBLIC semform::nurbs nlohmann_json::nlohmann_json PRIVATE TBB::tbb semform_build_flags)
set_target_properties(semform_kernel PROPERTIES EXPORT_NAME kernel)
semform_install_library(semform_kernel ${CMAKE_CURRENT_SOURCE_DIR}/include)
