# semform::validity — operation pipeline and checks (validity issue).
add_library(semform_validity INTERFACE)
add_library(semform::validity ALIAS semform_validity)
target_link_libraries(semform_validity INTERFACE semform::kernel semform::cells)
