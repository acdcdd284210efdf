# semform::io — exchange formats that need a translator library: STEP export
# through Open CASCADE (Debian's libocct-data-exchange-dev). OCCT is linked
# only by the plugin semform_step (libsemform_step.so), which semform::io
# loads the first time a process writes STEP: programs that link semform::io
# do not load OCCT's libraries at start-up (about 55 ms per command).
# Debian 12's OpenCASCADEConfig.cmake refers to visualisation targets it does
# not define (TKService) and fails, so the libraries are found one by one.
find_path(SEMFORM_OCCT_INCLUDE_DIR STEPCAFControl_Writer.hxx PATH_SUFFIXES opencascade REQUIRED)
set(SEMFORM_OCCT_LIBRARIES)
foreach(tk TKXDESTEP TKSTEP TKSTEPAttr TKSTEPBase TKSTEP209 TKXSBase TKXCAF TKVCAF TKLCAF TKCAF TKCDF TKShHealing
           TKTopAlgo TKGeomAlgo TKBRep TKGeomBase TKG3d TKG2d TKMath TKernel)
  find_library(SEMFORM_OCCT_${tk} ${tk} REQUIRED)
  list(APPEND SEMFORM_OCCT_LIBRARIES ${SEMFORM_OCCT_${tk}})
endforeach()
set(SEMFORM_OCCT_LIBRARIES ${SEMFORM_OCCT_LIBRARIES} PARENT_SCOPE)
set(SEMFORM_OCCT_INCLUDE_DIR ${SEMFORM_OCCT_INCLUDE_DIR} PARENT_SCOPE)

# The plugin: OCCT's translator behind one C entry point. Only that symbol is
# exported (the statically linked semform code stays private to it).
add_library(semform_step MODULE src/step_writer.cpp)
target_include_directories(semform_step PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(semform_step SYSTEM PRIVATE ${SEMFORM_OCCT_INCLUDE_DIR})
target_link_libraries(semform_step PRIVATE semform::nurbs ${SEMFORM_OCCT_LIBRARIES} semform_build_flags)
set_target_properties(semform_step PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_options(semform_step PRIVATE -Wl,--exclude-libs,ALL)
install(TARGETS semform_step LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/semform)

add_library(semform_io STATIC
  src/step.cpp
  src/plugin.cpp
)
add_library(semform::io ALIAS semform_io)
add_dependencies(semform_io semform_step) # whoever links the loader gets the plugin built
target_include_directories(semform_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_definitions(semform_io PRIVATE
  SEMFORM_STEP_PLUGIN_BUILT="$<TARGET_FILE:semform_step>"
  SEMFORM_STEP_PLUGIN_INSTALLED="${CMAKE_INSTALL_FULL_LIBDIR}/semform/libsemform_step.so")
target_link_libraries(semform_io PUBLIC semform::nurbs PRIVATE ${CMAKE_DL_LIBS} semform_build_flags)
set_target_properties(semform_io PROPERTIES EXPORT_NAME io)
semform_install_library(semform_io ${CMAKE_CURRENT_SOURCE_DIR}/include)
