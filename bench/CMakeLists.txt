find_package(benchmark REQUIRED)
find_package(TBB REQUIRED)

add_executable(bench_nurbs_eval bench_nurbs_eval.cpp)
target_link_libraries(bench_nurbs_eval PRIVATE semform::nurbs benchmark::benchmark TBB::tbb semform_build_flags)

# Open CASCADE is a benchmark-only peer: never linked into the libraries.
if(SEMFORM_BENCH_OCCT)
  find_path(SEMFORM_OCCT_INCLUDE Geom_BSplineSurface.hxx PATHS /usr/include/opencascade)
  find_library(SEMFORM_OCCT_TKG3D TKG3d)
  if(SEMFORM_OCCT_INCLUDE AND SEMFORM_OCCT_TKG3D)
    target_compile_definitions(bench_nurbs_eval PRIVATE SEMFORM_HAVE_OCCT=1)
    target_include_directories(bench_nurbs_eval SYSTEM PRIVATE ${SEMFORM_OCCT_INCLUDE})
    target_link_libraries(bench_nurbs_eval PRIVATE TKGeomBase TKG3d TKG2d TKMath TKernel)
  else()
    message(STATUS "Open CASCADE not found: NURBS benchmarks run without the OCCT comparison")
  endif()
endif()

add_executable(bench_solver bench_solver.cpp)
target_link_libraries(bench_solver PRIVATE semform::kernel benchmark::benchmark semform_build_flags)
target_compile_definitions(bench_solver PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

list(APPEND CMAKE_MODULE_PATH "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB")
find_package(OpenVDB REQUIRED)
add_executable(bench_cells bench_cells.cpp)
target_include_directories(bench_cells PRIVATE ${CMAKE_SOURCE_DIR}/implicit/src ${CMAKE_SOURCE_DIR}/cells/src)
target_link_libraries(bench_cells PRIVATE semform::cells OpenVDB::openvdb benchmark::benchmark semform_build_flags)
