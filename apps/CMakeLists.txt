add_executable(semform
  semform/main.cpp
  semform/json_input.cpp
  semform/cmd_nurbs.cpp
)
target_include_directories(semform PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/semform)
target_link_libraries(semform PRIVATE semform::nurbs nlohmann_json::nlohmann_json semform_build_flags)
