# The command line as a library (the executable and the fuzz targets run it)
# and the `semform` executable.
find_package(TBB REQUIRED)
# Option parsing: CLI11 (Debian libcli11-dev, header-only), in cli.cpp only.
find_package(CLI11 CONFIG REQUIRED)
# HTTP for `semform serve`: cpp-httplib (Debian libcpp-httplib-dev), in cmd_serve.cpp only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(semform_cli STATIC
  semform/cli.cpp
  semform/geometry_json.cpp
  semform/cmd_nurbs.cpp
  semform/cmd_solve.cpp
  semform/cmd_cells.cpp
  semform/cmd_export.cpp
  semform/cmd_render.cpp
  semform/cmd_check.cpp
  semform/cmd_serve.cpp
  semform/serve_connections.cpp
)
target_include_directories(semform_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/semform)
target_link_libraries(semform_cli PUBLIC semform::session semform::validity semform::cells semform::kernel semform::nurbs
                      TBB::tbb PRIVATE CLI11::CLI11 PkgConfig::HTTPLIB semform_build_flags)
# Where `semform serve` finds the page when run from the build tree (web/CMakeLists.txt).
set_source_files_properties(semform/cmd_serve.cpp PROPERTIES COMPILE_DEFINITIONS
                            "SEMFORM_WEB_DIR=\"${SEMFORM_WEB_BUILD_DIR}\"")

add_executable(semform semform/main.cpp)
target_link_libraries(semform PRIVATE semform_cli semform_build_flags)

semform_use_jemalloc(semform)
install(TARGETS semform RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
