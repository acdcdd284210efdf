# semform::implicit — OpenVDB level-set sampling (level-set issue).
add_library(semform_implicit INTERFACE)
add_library(semform::implicit ALIAS semform_implicit)
target_link_libraries(semform_implicit INTERFACE semform::nurbs)
