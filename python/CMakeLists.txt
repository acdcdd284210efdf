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
# The package's pure-Python part next to the extension.
add_custom_command(TARGET semform_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/semform/__init__.py
          ${SEMFORM_PYTHON_DIR}/semform/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/semform/__init__.pyi
          ${SEMFORM_PYTHON_DIR}/semform/__init__.pyi
  COMMAND ${CMAKE_COMMAND} -E touch ${SEMFORM_PYTHON_DIR}/semform/py.typed)
