# semform::io — exchange formats that need a translator library: STEP export
# through Open CASCADE (Debian's libocct-data-exchange-dev). Only this module
# includes OCCT's headers and links its libraries; the kernel libraries never do.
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
add_library(semform_io STATIC
  src/step_writer.cpp
)
add_library(semform::io ALIAS semform_io)
target_include_directories(semform_io PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(semform_io SYSTEM PRIVATE ${SEMFORM_OCCT_INCLUDE_DIR})
target_link_libraries(semform_io PUBLIC semform::nurbs
                      PRIVATE ${SEMFORM_OCCT_LIBRARIES} semform_build_flags)
set_target_properties(semform_io PROPERTIES EXPORT_NAME io)
semform_install_library(semform_io ${CMAKE_CURRENT_SOURCE_DIR}/include)
