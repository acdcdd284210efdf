# semform::cells — the cellular model (level-set issue).
add_library(semform_cells INTERFACE)
add_library(semform::cells ALIAS semform_cells)
target_link_libraries(semform_cells INTERFACE semform::implicit)
