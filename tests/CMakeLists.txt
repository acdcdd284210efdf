find_package(GTest REQUIRED)
include(GoogleTest)

add_library(semform_test_common INTERFACE)
target_include_directories(semform_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)

add_executable(nurbs_tests
  nurbs/test_knot_vector.cpp
  nurbs/test_curve.cpp
  nurbs/test_interpolation.cpp
  nurbs/test_surface.cpp
  nurbs/test_primitives.cpp
  nurbs/test_brep.cpp
  nurbs/test_construction.cpp
  nurbs/test_tessellation.cpp
  nurbs/test_continuity.cpp
)
target_link_libraries(nurbs_tests PRIVATE semform::nurbs semform_test_common GTest::gtest_main semform_build_flags)
gtest_discover_tests(nurbs_tests DISCOVERY_TIMEOUT 60)

add_executable(kernel_tests
  kernel/test_point_solver.cpp
  kernel/test_expression.cpp
  kernel/test_json_reader.cpp
  kernel/test_json_writer.cpp
  kernel/test_model.cpp
  kernel/test_hostile_input.cpp
)
target_link_libraries(kernel_tests PRIVATE semform::kernel TBB::tbb semform_test_common GTest::gtest_main semform_build_flags)
target_compile_definitions(kernel_tests PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(kernel_tests DISCOVERY_TIMEOUT 60)

add_executable(implicit_tests
  implicit/test_level_set.cpp
)
target_link_libraries(implicit_tests PRIVATE semform::implicit semform_test_common GTest::gtest_main semform_build_flags)
gtest_discover_tests(implicit_tests DISCOVERY_TIMEOUT 60)

find_package(TBB REQUIRED)
add_executable(cells_tests
  cells/test_cellular_model.cpp
  cells/test_colours.cpp
  cells/test_overlaps.cpp
  cells/test_sampling.cpp
)
target_link_libraries(cells_tests PRIVATE semform::cells TBB::tbb semform_test_common GTest::gtest_main semform_build_flags)
target_compile_definitions(cells_tests PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(cells_tests DISCOVERY_TIMEOUT 60)

add_executable(validity_tests
  validity/test_validity.cpp
  validity/test_exact_solid.cpp
)
target_include_directories(validity_tests PRIVATE ${CMAKE_SOURCE_DIR}/validity/src) # exact_solid.h
target_link_libraries(validity_tests PRIVATE semform::validity TBB::tbb nlohmann_json::nlohmann_json semform_test_common GTest::gtest_main semform_build_flags)
target_compile_definitions(validity_tests PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(validity_tests DISCOVERY_TIMEOUT 60)
# The standard library over 256 samples per class (a few minutes on 2 cores):
# opt-in, `ctest -L heavy`; scripts/test runs the 16-sample pass above.
add_test(NAME standard_library_256
         COMMAND validity_tests --gtest_filter=Validity.EveryStandardClassValidatesOverItsParameterSpace)
set_tests_properties(standard_library_256 PROPERTIES ENVIRONMENT SEMFORM_CLASS_SAMPLES=256 LABELS heavy)

# Tests that write STEP in the Asan build: OCCT's one-time registrations are
# never freed (tests/lsan_occt.supp says which; full stacks so only they match).
add_executable(session_tests session/test_sweep.cpp)
target_link_libraries(session_tests PRIVATE semform::session TBB::tbb semform_test_common GTest::gtest_main semform_build_flags)
target_compile_definitions(session_tests PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(session_tests DISCOVERY_TIMEOUT 60)

set(SEMFORM_OCCT_TEST_PROPERTIES)
if(SEMFORM_BUILD_TYPE_UPPER STREQUAL "ASAN")
  set(SEMFORM_OCCT_TEST_PROPERTIES PROPERTIES ENVIRONMENT
      "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan_occt.supp:fast_unwind_on_malloc=0")
endif()

# STEP export read back by Open CASCADE's reader (the test dependency of semform::io).
add_executable(io_tests io/test_step.cpp)
target_include_directories(io_tests SYSTEM PRIVATE ${SEMFORM_OCCT_INCLUDE_DIR})
target_link_libraries(io_tests PRIVATE semform::io semform::kernel ${SEMFORM_OCCT_LIBRARIES} GTest::gtest_main semform_build_flags)
target_compile_definitions(io_tests PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60 ${SEMFORM_OCCT_TEST_PROPERTIES})

# Clearance and contact against closed forms and against Open CASCADE's
# BRepExtrema_DistShapeShape on the same solids, read back from semform's STEP.
add_executable(gap_tests cells/test_gap.cpp)
target_include_directories(gap_tests SYSTEM PRIVATE ${SEMFORM_OCCT_INCLUDE_DIR})
target_link_libraries(gap_tests PRIVATE semform::cells semform::io semform::kernel TBB::tbb nlohmann_json::nlohmann_json
                      ${SEMFORM_OCCT_LIBRARIES} semform_test_common GTest::gtest_main semform_build_flags)
target_compile_definitions(gap_tests PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(gap_tests DISCOVERY_TIMEOUT 60 ${SEMFORM_OCCT_TEST_PROPERTIES})

# The CLI, run as a user would: real files in, exit codes and JSON out.
if(TARGET semform)
  add_executable(cli_tests cli/test_cli.cpp)
  find_package(OpenEXR REQUIRED CONFIG)
  target_link_libraries(cli_tests PRIVATE semform::nurbs OpenEXR::OpenEXR nlohmann_json::nlohmann_json semform_test_common GTest::gtest_main semform_build_flags)
  target_compile_definitions(cli_tests PRIVATE SEMFORM_BIN="$<TARGET_FILE:semform>" SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                             SEMFORM_ENGINE="$<TARGET_FILE:semform_engine>" SEMFORM_WHOLE="$<TARGET_FILE:semform_whole>")
  add_dependencies(cli_tests semform semform_engine semform_whole)
  gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60 ${SEMFORM_OCCT_TEST_PROPERTIES})
  # Progress on a terminal (a pseudo-terminal from Python's pty), none in pipes.
  find_package(Python COMPONENTS Interpreter)
  if(Python_Interpreter_FOUND)
    add_test(NAME cli_progress COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_progress.py)
    set_tests_properties(cli_progress PROPERTIES ENVIRONMENT
                         "SEMFORM_BIN=$<TARGET_FILE:semform>;SEMFORM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  endif()
endif()

# The Python module (PYTHON.md), with Debian's python3 and pytest.
# In the Asan build the interpreter needs the sanitizer runtimes preloaded
# (and leak reports off: CPython keeps its objects at exit); not under Tsan.
# Samples spread over MPI ranks (sweep, validate-class) under mpirun -np 1, 2, 4.
find_program(SEMFORM_MPIRUN mpirun)
if(TARGET semform AND SEMFORM_HAVE_MPI AND SEMFORM_MPIRUN AND NOT SEMFORM_BUILD_TYPE_UPPER MATCHES "^(ASAN|TSAN)$")
  add_test(NAME mpi COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/mpi)
  set_tests_properties(mpi PROPERTIES TIMEOUT 600 ENVIRONMENT
                       "SEMFORM_BIN=$<TARGET_FILE:semform>;SEMFORM_SOURCE_DIR=${CMAKE_SOURCE_DIR};SEMFORM_PYTHON_DIR=${SEMFORM_PYTHON_DIR}")
endif()

if(TARGET semform_python AND NOT SEMFORM_BUILD_TYPE_UPPER STREQUAL "TSAN")
  add_test(NAME python_module
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set(SEMFORM_PYTHON_TEST_ENV
      "PYTHONPATH=${SEMFORM_PYTHON_DIR};SEMFORM_BIN=$<TARGET_FILE:semform>;SEMFORM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  if(SEMFORM_BUILD_TYPE_UPPER STREQUAL "ASAN")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE SEMFORM_LIBASAN
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE SEMFORM_LIBUBSAN
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND SEMFORM_PYTHON_TEST_ENV "LD_PRELOAD=${SEMFORM_LIBASAN} ${SEMFORM_LIBUBSAN}" "ASAN_OPTIONS=detect_leaks=0")
  endif()
  set_tests_properties(python_module PROPERTIES ENVIRONMENT "${SEMFORM_PYTHON_TEST_ENV}")
endif()

# semform as a C++ library: installed, found and linked by another project
# (not in the sanitizer builds, whose libraries need the sanitizer runtimes).
if(NOT SEMFORM_BUILD_TYPE_UPPER MATCHES "^(ASAN|TSAN)$")
  add_test(NAME cmake_package
           COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DSRC=${CMAKE_SOURCE_DIR}
                   -DWORK=${CMAKE_BINARY_DIR}/package_test -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run_consumer.cmake)
endif()

# The committed .clang-format is checked, not just present.
find_program(SEMFORM_CLANG_FORMAT NAMES clang-format clang-format-14)
if(SEMFORM_CLANG_FORMAT)
  file(GLOB_RECURSE SEMFORM_FORMATTED_SOURCES CONFIGURE_DEPENDS
       ${CMAKE_SOURCE_DIR}/nurbs/*.h ${CMAKE_SOURCE_DIR}/nurbs/*.cpp ${CMAKE_SOURCE_DIR}/kernel/*.h ${CMAKE_SOURCE_DIR}/kernel/*.cpp
       ${CMAKE_SOURCE_DIR}/implicit/*.h ${CMAKE_SOURCE_DIR}/implicit/*.cpp ${CMAKE_SOURCE_DIR}/cells/*.h ${CMAKE_SOURCE_DIR}/cells/*.cpp
       ${CMAKE_SOURCE_DIR}/validity/*.h ${CMAKE_SOURCE_DIR}/validity/*.cpp ${CMAKE_SOURCE_DIR}/apps/*.h ${CMAKE_SOURCE_DIR}/apps/*.cpp
       ${CMAKE_SOURCE_DIR}/session/*.h ${CMAKE_SOURCE_DIR}/session/*.cpp ${CMAKE_SOURCE_DIR}/python/*.cpp
       ${CMAKE_SOURCE_DIR}/fuzz/*.h ${CMAKE_SOURCE_DIR}/fuzz/*.cpp
       ${CMAKE_SOURCE_DIR}/tests/*.h ${CMAKE_SOURCE_DIR}/tests/*.cpp ${CMAKE_SOURCE_DIR}/bench/*.h ${CMAKE_SOURCE_DIR}/bench/*.cpp)
  add_test(NAME clang_format COMMAND ${SEMFORM_CLANG_FORMAT} --dry-run --Werror ${SEMFORM_FORMATTED_SOURCES})
endif()

# Writes under faults: full disk (tmpfs or injected ENOSPC) and SIGKILL during
# the write; and the memory budget holding (tests/faults). Not in the sanitizer builds: their runtimes must be
# the first library loaded, and they own write() themselves.
if(TARGET semform AND NOT SEMFORM_BUILD_TYPE_UPPER MATCHES "^(ASAN|TSAN)$")
  add_library(semform_write_faults MODULE faults/write_faults_preload.cpp)
  target_link_libraries(semform_write_faults PRIVATE ${CMAKE_DL_LIBS} semform_build_flags)
  foreach(t write_faults memory_budget)
    add_test(NAME ${t} COMMAND /usr/bin/python3 -m pytest -q -s -p no:cacheprovider
                               ${CMAKE_CURRENT_SOURCE_DIR}/faults/test_${t}.py)
    set_tests_properties(${t} PROPERTIES ENVIRONMENT
      "SEMFORM_BIN=$<TARGET_FILE:semform>;SEMFORM_SOURCE_DIR=${CMAKE_SOURCE_DIR};SEMFORM_FAULTS_PRELOAD=$<TARGET_FILE:semform_write_faults>")
  endforeach()
  add_dependencies(semform_write_faults semform)
endif()

# `semform mesh` (CLI.md, issue 27): the files read back by Gmsh's Python API
# and meshio (Debian's python3-gmsh and python3-meshio), volumes and areas
# against closed forms.
if(TARGET semform)
  add_test(NAME mesh COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/mesh)
  set_tests_properties(mesh PROPERTIES TIMEOUT 600 ENVIRONMENT
                       "SEMFORM_BIN=$<TARGET_FILE:semform>;SEMFORM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endif()

# `semform serve` (SERVE.md): its JSON API from Python (a server per test on a
# free port), and the page in Debian's headless chromium driven by
# playwright-core (installed with three.js by web/CMakeLists.txt), with a
# screenshot of every state under serve-screens/.
if(TARGET semform)
  add_test(NAME serve_api COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
                                  ${CMAKE_CURRENT_SOURCE_DIR}/serve/test_serve_api.py)
  set_tests_properties(serve_api PROPERTIES ENVIRONMENT
                       "SEMFORM_BIN=$<TARGET_FILE:semform>;SEMFORM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  # Hostile and broken clients (issue 31): forged origins, unframed and
  # oversized bodies, slow and stalled connections, SIGTERM mid-list.
  add_test(NAME serve_hostile COMMAND /usr/bin/python3 -m pytest -q -s -p no:cacheprovider
                                      ${CMAKE_CURRENT_SOURCE_DIR}/serve/test_serve_hostile.py)
  set_tests_properties(serve_hostile PROPERTIES TIMEOUT 300 ENVIRONMENT
                       "SEMFORM_BIN=$<TARGET_FILE:semform>;SEMFORM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  find_program(SEMFORM_NODE node)
  find_program(SEMFORM_CHROMIUM chromium)
  if(SEMFORM_WEB_PAGE AND SEMFORM_NODE AND SEMFORM_CHROMIUM AND NOT SEMFORM_BUILD_TYPE_UPPER MATCHES "^(ASAN|TSAN)$")
    add_test(NAME serve_page COMMAND ${SEMFORM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/serve/test_page.mjs $<TARGET_FILE:semform>
                                     ${CMAKE_SOURCE_DIR}/examples/freeform_boss.json ${CMAKE_BINARY_DIR}/serve-screens)
    set_tests_properties(serve_page PROPERTIES TIMEOUT 300 ENVIRONMENT
                         "SEMFORM_WEB_DEPS=${SEMFORM_WEB_DEPS_DIR};SEMFORM_CHROMIUM=${SEMFORM_CHROMIUM}")
  elseif(NOT SEMFORM_BUILD_TYPE_UPPER MATCHES "^(ASAN|TSAN)$")
    message(WARNING "serve_page (the browser test) needs npm, node and chromium: scripts/setup installs them")
  endif()
endif()
