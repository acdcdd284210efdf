# The `semform` Python module (PYTHON.md): a CPython extension for Debian's
# python3 (pybind11 from Debian), laid out as a package in build/python:
#   PYTHONPATH=build/python /usr/bin/python3 -c "import semform"
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG REQUIRED)

pybind11_add_module(semform_python MODULE NO_EXTRAS semform_module.cpp)
set_target_properties(semform_python PROPERTIES
  OUTPUT_NAME _semform
  LIBRARY_OUTPUT_DIRECTORY ${SEMFORM_PYTHON_DIR}/semform)
target_link_libraries(semform_python PRIVATE semform::session semform_build_flags)
# The package's pure-Python part next to the extension, copied whenever it
# changes (not only when the extension relinks).
set(SEMFORM_PYTHON_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/semform/__init__.py ${CMAKE_CURRENT_SOURCE_DIR}/semform/__init__.pyi)
add_custom_command(
  OUTPUT ${SEMFORM_PYTHON_DIR}/semform/__init__.py ${SEMFORM_PYTHON_DIR}/semform/__init__.pyi
         ${SEMFORM_PYTHON_DIR}/semform/py.typed
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SEMFORM_PYTHON_DIR}/semform
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/semform/__init__.py
          ${SEMFORM_PYTHON_DIR}/semform/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/semform/__init__.pyi
          ${SEMFORM_PYTHON_DIR}/semform/__init__.pyi
  COMMAND ${CMAKE_COMMAND} -E touch ${SEMFORM_PYTHON_DIR}/semform/py.typed
  DEPENDS ${SEMFORM_PYTHON_SOURCES})
add_custom_target(semform_python_package ALL
  DEPENDS ${SEMFORM_PYTHON_DIR}/semform/__init__.py ${SEMFORM_PYTHON_DIR}/semform/__init__.pyi
          ${SEMFORM_PYTHON_DIR}/semform/py.typed)
add_dependencies(semform_python semform_python_package)
