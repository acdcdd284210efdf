# semform::session — one modelling session in memory (the CLI's one-shot
# runs, the Python module, `semform serve`): history and the incremental pipeline.
add_library(semform_session STATIC
  src/session.cpp
  src/documents.cpp
  src/scene.cpp
  src/sweep.cpp
)
add_library(semform::session ALIAS semform_session)
target_include_directories(semform_session PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(semform_session PUBLIC semform::validity semform::cells semform::kernel nlohmann_json::nlohmann_json
                      PRIVATE semform::io semform_build_flags)
set_target_properties(semform_session PROPERTIES EXPORT_NAME session)
semform_install_library(semform_session ${CMAKE_CURRENT_SOURCE_DIR}/include)
