# libFuzzer targets (clang only): configure with -DCMAKE_CXX_COMPILER=clang++ -DPATHLAB_FUZZ=ON
# (the `fuzz` preset; `./pathlab fuzz SECONDS` builds and runs them over tests/fuzz/corpus/).
foreach(target scene_fuzzer experiment_fuzzer results_fuzzer)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE pathlab_experiments pathlab_renderer)
  target_compile_definitions(${target} PRIVATE PATHLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
