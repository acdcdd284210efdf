cmake_minimum_required(VERSION 3.20)
project(semform VERSION 0.1.0 LANGUAGES CXX)

# ---------------------------------------------------------------------------
# Options
# ---------------------------------------------------------------------------
option(SEMFORM_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(SEMFORM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SEMFORM_BUILD_BENCH "Build the Google Benchmark harnesses" OFF)
option(SEMFORM_BUILD_PYTHON "Build the semform Python module (needs Debian's pybind11-dev, python3-dev)" ON)
option(SEMFORM_FUZZ "Build the libFuzzer targets of fuzz/ (clang, build type Fuzz; scripts/fuzz)" OFF)
option(SEMFORM_BENCH_OCCT "Build the Open CASCADE comparison benchmarks (benchmark-only dependency)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The libraries are linked into the Python extension too (a shared object).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(SEMFORM_CCACHE ccache)
if(SEMFORM_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${SEMFORM_CCACHE})
endif()

# Sanitizer build type: cmake -DCMAKE_BUILD_TYPE=Asan (address + undefined behaviour).
set(CMAKE_CXX_FLAGS_ASAN "-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined"
    CACHE STRING "Flags for the Asan build type" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_ASAN "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_ASAN "-fsanitize=address,undefined" CACHE STRING "" FORCE)
# Fuzz build type (clang): semform's own code instrumented for libFuzzer's
# coverage, address and undefined behaviour (line tables only for the
# reports' stacks: full debug information cost about 15 % of the build), but
# see semform_library_heavy_sources.
set(CMAKE_CXX_FLAGS_FUZZ
    "-O1 -gline-tables-only -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
    CACHE STRING "Flags for the Fuzz build type" FORCE)
# The few sources that include OpenVDB or CGAL (their templates are most of
# what they compile) are neither sanitized nor instrumented in the Fuzz
# build: with clang's sanitizers one took 4 min 21 s instead of 1 min 31 s,
# and together they were 43 % of the fuzz build on a fresh machine (issue 30).
# Their code is the libraries' (the inputs reach it through semform's own,
# instrumented, code); the Asan build (scripts/test --asan) sanitizes them.
# Numeric kernels (NURBS evaluation, quadrature, tessellation) keep their
# edge coverage and sanitizers in the Fuzz build but trace no comparisons:
# libFuzzer's comparison tracing in their loops took 43 % of fuzz_document's
# time (issue 30: under 100 inputs a second). Parsers keep it: it is what
# finds the keywords and numbers an input must hit.
function(semform_numeric_sources)
  if(SEMFORM_BUILD_TYPE_UPPER STREQUAL "FUZZ") # set below, before any module is added
    set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-fno-sanitize-coverage=trace-cmp")
  endif()
endfunction()
function(semform_library_heavy_sources)
  if(SEMFORM_BUILD_TYPE_UPPER STREQUAL "FUZZ")
    set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-fno-sanitize=all")
  endif()
endfunction()
set(CMAKE_EXE_LINKER_FLAGS_FUZZ "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_CXX_FLAGS_TSAN "-O1 -g -fsanitize=thread" CACHE STRING "Flags for the Tsan build type" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_TSAN "-fsanitize=thread" CACHE STRING "" FORCE)

# Every semform target gets the same warnings and floating-point model
# (reproducible results: no fused multiply-add contraction).
add_library(semform_build_flags INTERFACE)
target_compile_options(semform_build_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wconversion -Wno-sign-conversion
  -ffp-contract=off
  # GCC 12 reports a false -Wrestrict inside std::string concatenation (GCC bug 105329).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>
  $<$<BOOL:${SEMFORM_WERROR}>:-Werror>)
# Preconditions stay checked in Debug and sanitizer builds (STYLE.md: two tiers of errors).
target_compile_definitions(semform_build_flags INTERFACE $<$<CONFIG:Debug,Asan,Tsan,Fuzz>:SEMFORM_CHECKS=1>)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.2 REQUIRED)

# jemalloc for the executables users run (not in the sanitizer builds, whose
# runtimes own malloc), configured by apps/jemalloc_conf.cpp: sampling, the
# cellular model and the overlaps allocate and free hundreds of MB of arrays
# per run from parallel threads (docs/benchmarks.md).
string(TOUPPER "${CMAKE_BUILD_TYPE}" SEMFORM_BUILD_TYPE_UPPER)
set(SEMFORM_USE_JEMALLOC OFF)
if(NOT SEMFORM_BUILD_TYPE_UPPER MATCHES "^(ASAN|TSAN|FUZZ)$")
  find_library(SEMFORM_JEMALLOC jemalloc)
  if(SEMFORM_JEMALLOC)
    set(SEMFORM_USE_JEMALLOC ON)
  else()
    message(STATUS "jemalloc not found: executables use the C library's malloc")
  endif()
endif()
function(semform_use_jemalloc target)
  if(SEMFORM_USE_JEMALLOC)
    target_sources(${target} PRIVATE ${CMAKE_SOURCE_DIR}/apps/jemalloc_conf.cpp)
    target_link_libraries(${target} PRIVATE ${SEMFORM_JEMALLOC})
  endif()
endfunction()

# Installing: the libraries, their headers and a CMake package, so that
# another project writes find_package(semform) and links semform::validity
# (docs/architecture.md, "Using semform from C++").
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(SEMFORM_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/semform)
install(TARGETS semform_build_flags EXPORT semformTargets)
function(semform_install_library target headers)
  install(TARGETS ${target} EXPORT semformTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${headers}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

add_subdirectory(nurbs)
add_subdirectory(kernel)
add_subdirectory(implicit)
add_subdirectory(cells)
add_subdirectory(validity)
add_subdirectory(io)
add_subdirectory(session)
add_subdirectory(web)

add_subdirectory(apps)
if(SEMFORM_BUILD_PYTHON)
  # Debian's interpreter, not whichever python3 comes first on PATH (pyenv, venvs).
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the semform module is built for")
  set(SEMFORM_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
  add_subdirectory(python)
endif()

install(EXPORT semformTargets NAMESPACE semform:: DESTINATION ${SEMFORM_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/semformConfig.cmake.in ${CMAKE_BINARY_DIR}/semformConfig.cmake
                              INSTALL_DESTINATION ${SEMFORM_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/semformConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/semformConfig.cmake ${CMAKE_BINARY_DIR}/semformConfigVersion.cmake
        DESTINATION ${SEMFORM_INSTALL_CMAKEDIR})

if(SEMFORM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SEMFORM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SEMFORM_FUZZ)
  add_subdirectory(fuzz)
endif()
