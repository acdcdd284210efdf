add_executable(semform
  semform/main.cpp
  semform/geometry_json.cpp
  semform/cmd_nurbs.cpp
  semform/cmd_solve.cpp
  semform/cmd_cells.cpp
  semform/cmd_export.cpp
  semform/cmd_render.cpp
  semform/cmd_check.cpp
)
target_include_directories(semform PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/semform)
find_package(TBB REQUIRED)
target_link_libraries(semform PRIVATE semform::session semform::validity semform::cells semform::kernel semform::nurbs TBB::tbb semform_build_flags)

semform_use_jemalloc(semform)
install(TARGETS semform RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
