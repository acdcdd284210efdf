# libFuzzer targets (fuzz/README.md): built with clang when SEMFORM_FUZZ is
# on (scripts/fuzz configures that build in build-fuzz/).
foreach(target fuzz_document fuzz_nurbs fuzz_ops fuzz_expression fuzz_serve)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE semform_cli semform_build_flags)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${target} PRIVATE SEMFORM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                             SEMFORM_FUZZ_DEFAULT_WORK="${CMAKE_BINARY_DIR}/fuzz-work")
endforeach()
