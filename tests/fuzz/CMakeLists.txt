# libFuzzer targets (clang only), in the sanitizer build: configure with -DCMAKE_CXX_COMPILER=clang++
# -DPATHLAB_SANITIZE=ON -DPATHLAB_FUZZ=ON (the `asan` preset; `./pathlab fuzz SECONDS` builds and runs them over
# tests/fuzz/corpus/).
foreach(target scene_fuzzer experiment_fuzzer results_fuzzer)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE pathlab_experiments pathlab_renderer)
  target_compile_definitions(${target} PRIVATE PATHLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_compile_options(${target} PRIVATE ${PATHLAB_SANITIZE_OPTIONS} ${PATHLAB_FUZZ_COVERAGE})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
