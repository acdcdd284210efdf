add_executable(semform
  semform/main.cpp
  semform/geometry_json.cpp
  semform/cmd_nurbs.cpp
  semform/cmd_solve.cpp
)
target_include_directories(semform PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/semform)
target_link_libraries(semform PRIVATE semform::kernel semform::nurbs semform_build_flags)
