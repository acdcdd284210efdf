# semform::kernel — feature classes, definition-point solver, feature model.
# Filled in by the feature-model issue; the target exists now so that the
# dependency structure (nurbs <- kernel <- validity <- apps) is fixed.
add_library(semform_kernel INTERFACE)
add_library(semform::kernel ALIAS semform_kernel)
target_link_libraries(semform_kernel INTERFACE semform::nurbs nlohmann_json::nlohmann_json)
