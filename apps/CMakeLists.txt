# The command line as a library (the executable and the fuzz targets run it)
# and the `semform` executable.
find_package(TBB REQUIRED)
# Option parsing: CLI11 (Debian libcli11-dev, header-only), in cli.cpp only.
find_package(CLI11 CONFIG REQUIRED)
# HTTP for `semform serve`: cpp-httplib (Debian libcpp-httplib-dev), in cmd_serve.cpp only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# What the executable runs itself (cli.cpp's runHere): options, `nurbs`,
# `solve`, edits the document alone refuses. Linked into the executable with
# --as-needed, it must reach no voxel engine (tests/cli: the executable does
# not need libopenvdb).
add_library(semform_cli_here STATIC
  semform/cli.cpp
  semform/geometry_json.cpp
  semform/cmd_nurbs.cpp
  semform/cmd_solve.cpp
  semform/edit_command.cpp
)
target_include_directories(semform_cli_here PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/semform)
target_link_libraries(semform_cli_here PUBLIC semform::session semform::validity semform::cells semform::kernel
                      semform::nurbs TBB::tbb PRIVATE CLI11::CLI11 semform_build_flags)

# Every command (dispatch.cpp's run): the engine, the tests and the fuzz targets.
add_library(semform_cli STATIC
  semform/dispatch.cpp
  semform/cmd_cells.cpp
  semform/cmd_export.cpp
  semform/cmd_mesh.cpp
  semform/cmd_render.cpp
  semform/cmd_check.cpp
  semform/cmd_serve.cpp
  semform/cmd_sweep.cpp
  semform/serve_connections.cpp
  semform/spread.cpp
)
target_include_directories(semform_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/semform)
target_link_libraries(semform_cli PUBLIC semform_cli_here semform::session semform::validity semform::cells
                      semform::kernel semform::nurbs TBB::tbb PRIVATE CLI11::CLI11 PkgConfig::HTTPLIB semform::io
                      ${CMAKE_DL_LIBS} semform_build_flags)

# Samples spread over MPI ranks (sweep, validate-class): OpenMPI (Debian's
# libopenmpi-dev) is linked only by the plugin semform_mpi, which a process
# loads only when mpirun started it (spread.cpp). Without OpenMPI the build
# goes on and the commands run in one process.
option(SEMFORM_MPI "Build the MPI plugin when MPI is found" ON)
if(SEMFORM_MPI)
  set(MPI_CXX_SKIP_MPICXX ON) # the C API only (the C++ bindings are deprecated)
  find_package(MPI COMPONENTS CXX)
endif()
if(SEMFORM_MPI AND MPI_CXX_FOUND)
  add_library(semform_mpi MODULE semform/mpi_plugin.cpp)
  target_include_directories(semform_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/semform)
  target_link_libraries(semform_mpi PRIVATE semform::validity_core semform::nurbs MPI::MPI_CXX semform_build_flags)
  set_target_properties(semform_mpi PROPERTIES PREFIX "lib" OUTPUT_NAME semform_mpi CXX_VISIBILITY_PRESET hidden
                        VISIBILITY_INLINES_HIDDEN ON)
  target_link_options(semform_mpi PRIVATE -Wl,--exclude-libs,ALL -Wl,--as-needed)
  install(TARGETS semform_mpi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/semform)
  add_dependencies(semform_cli semform_mpi)
  set_source_files_properties(semform/spread.cpp PROPERTIES COMPILE_DEFINITIONS
    "SEMFORM_MPI_PLUGIN_BUILT=\"$<TARGET_FILE:semform_mpi>\";SEMFORM_MPI_PLUGIN_INSTALLED=\"${CMAKE_INSTALL_FULL_LIBDIR}/semform/libsemform_mpi.so\"")
  set(SEMFORM_HAVE_MPI ON PARENT_SCOPE)
  message(STATUS "semform: MPI plugin on (${MPI_CXX_LIBRARIES})")
else()
  set(SEMFORM_HAVE_MPI OFF PARENT_SCOPE)
  message(STATUS "semform: no MPI: sweep and validate-class run in one process")
endif()
# Where `semform serve` finds the page when run from the build tree (web/CMakeLists.txt).
set_source_files_properties(semform/cmd_serve.cpp PROPERTIES COMPILE_DEFINITIONS
                            "SEMFORM_WEB_DIR=\"${SEMFORM_WEB_BUILD_DIR}\"")

# The voxel engine: every command, loaded by the executable with dlopen.
# The static libraries' symbols stay inside it (--exclude-libs): nothing to
# bind at load but its own entry and what it takes from shared libraries.
add_library(semform_engine MODULE semform/engine.cpp)
target_link_libraries(semform_engine PRIVATE semform_cli semform_build_flags)
target_link_options(semform_engine PRIVATE -Wl,--exclude-libs,ALL -Wl,--as-needed)
set_target_properties(semform_engine PROPERTIES PREFIX "lib" OUTPUT_NAME semform_engine)

# The executable: runHere, else the engine.
set(SEMFORM_ENGINE_DIR ${CMAKE_INSTALL_LIBDIR}/semform)
file(RELATIVE_PATH engine_from_bin ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}
     ${CMAKE_INSTALL_PREFIX}/${SEMFORM_ENGINE_DIR}/libsemform_engine.so)
add_executable(semform semform/main.cpp)
target_compile_definitions(semform PRIVATE SEMFORM_ENGINE_FROM_BIN="${engine_from_bin}")
target_link_libraries(semform PRIVATE semform_cli_here ${CMAKE_DL_LIBS} semform_build_flags)
target_link_options(semform PRIVATE -Wl,--as-needed)
add_dependencies(semform semform_engine)

semform_use_jemalloc(semform)

# Every command in one process with everything linked up front, as the
# executable was before the engine was split off: the tests compare the
# executable's own answers against it, the start-up benchmark its time. Not installed.
add_executable(semform_whole semform/whole.cpp)
target_link_libraries(semform_whole PRIVATE semform_cli semform_build_flags)
semform_use_jemalloc(semform_whole)
install(TARGETS semform RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS semform_engine LIBRARY DESTINATION ${SEMFORM_ENGINE_DIR})
