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
target_include_directories(bench_cells PRIVATE ${CMAKE_SOURCE_DIR}/cells/src)
target_link_libraries(bench_cells PRIVATE semform::cells semform_implicit_internal OpenVDB::openvdb benchmark::benchmark semform_build_flags)

add_executable(bench_validity bench_validity.cpp)
semform_use_jemalloc(bench_validity) # as the semform executable runs (OCCT in the same process alike)
target_link_libraries(bench_validity PRIVATE semform::validity nlohmann_json::nlohmann_json benchmark::benchmark semform_build_flags)
target_compile_definitions(bench_validity PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(SEMFORM_BENCH_OCCT)
  # Debian's OCCT 7.6.3 leaves out a header every B-rep header includes; the
  # team's shim provides it (SEMFORM_OCCT_SHIM, default ../shared/peers/occt-shim).
  set(SEMFORM_OCCT_SHIM "${CMAKE_SOURCE_DIR}/../shared/peers/occt-shim" CACHE PATH "folder with NCollection_AliasedArray.hxx")
  find_library(SEMFORM_OCCT_TKBO TKBO)
  if(SEMFORM_OCCT_INCLUDE AND SEMFORM_OCCT_TKBO AND EXISTS "${SEMFORM_OCCT_SHIM}/NCollection_AliasedArray.hxx")
    target_compile_definitions(bench_validity PRIVATE SEMFORM_HAVE_OCCT=1)
    target_include_directories(bench_validity SYSTEM PRIVATE ${SEMFORM_OCCT_INCLUDE} ${SEMFORM_OCCT_SHIM})
    target_include_directories(bench_validity PRIVATE ${CMAKE_SOURCE_DIR}/io/src) # occt_surface.h
    target_link_libraries(bench_validity PRIVATE TKBO TKBool TKPrim TKMesh TKTopAlgo TKGeomAlgo TKBRep TKGeomBase TKG3d TKG2d TKMath TKernel)
  else()
    message(STATUS "Open CASCADE B-rep headers or the shim not found: validity benchmarks run without BOPAlgo_CellsBuilder")
  endif()
endif()

# The benchmark families of issue 26 (bench/families/families.py), against
# OCCT's General Fuse on the solids semform exports as STEP.
add_executable(bench_families bench_families.cpp)
semform_use_jemalloc(bench_families)
target_link_libraries(bench_families PRIVATE semform::cells semform::io semform::kernel benchmark::benchmark semform_build_flags)
target_compile_definitions(bench_families PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(SEMFORM_BENCH_OCCT AND SEMFORM_OCCT_INCLUDE AND SEMFORM_OCCT_TKBO AND EXISTS "${SEMFORM_OCCT_SHIM}/NCollection_AliasedArray.hxx")
  find_library(SEMFORM_OCCT_TKSTEP TKSTEP)
  if(SEMFORM_OCCT_TKSTEP)
    target_compile_definitions(bench_families PRIVATE SEMFORM_HAVE_OCCT=1)
    target_include_directories(bench_families SYSTEM PRIVATE ${SEMFORM_OCCT_INCLUDE} ${SEMFORM_OCCT_SHIM})
    target_link_libraries(bench_families PRIVATE TKSTEP TKSTEPAttr TKSTEPBase TKSTEP209 TKXSBase TKShHealing TKBO TKBool
                                                 TKTopAlgo TKGeomAlgo TKBRep TKGeomBase TKG3d TKG2d TKMath TKernel)
  endif()
endif()

# Process start-up from the shell: the executable against everything linked up front.
add_executable(bench_startup bench_startup.cpp)
target_link_libraries(bench_startup PRIVATE benchmark::benchmark semform_build_flags)
target_compile_definitions(bench_startup PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" SEMFORM_BIN="$<TARGET_FILE:semform>"
                                                 SEMFORM_WHOLE="$<TARGET_FILE:semform_whole>")
add_dependencies(bench_startup semform semform_engine semform_whole)

# Sweeps over MPI ranks (issue 28): mpirun -np K semform sweep against K = 1.
find_program(SEMFORM_BENCH_MPIRUN mpirun)
if(SEMFORM_HAVE_MPI AND SEMFORM_BENCH_MPIRUN)
  add_executable(bench_sweep bench_sweep.cpp)
  target_link_libraries(bench_sweep PRIVATE benchmark::benchmark nlohmann_json::nlohmann_json semform_build_flags)
  target_compile_definitions(bench_sweep PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" SEMFORM_BIN="$<TARGET_FILE:semform>"
                                                 SEMFORM_MPIRUN="${SEMFORM_BENCH_MPIRUN}")
  add_dependencies(bench_sweep semform semform_engine semform_mpi)
endif()
