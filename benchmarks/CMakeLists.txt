add_executable(pathlab_kernels kernels.cpp)
target_link_libraries(pathlab_kernels PRIVATE pathlab_experiments pathlab_renderer benchmark::benchmark)
target_compile_definitions(pathlab_kernels PRIVATE PATHLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(PATHLAB_BUILD_TESTS)
  # A benchmark is not a test: CI only checks that the binary runs, very briefly.
  add_test(NAME benchmarks.kernels_run COMMAND pathlab_kernels --benchmark_min_time=0.001)
  add_test(NAME benchmarks.bench_command_runs
           COMMAND $<TARGET_FILE:pathlab> bench --width 16 --spp 2 --memory-width 16 --repeats 1 --out ${CMAKE_BINARY_DIR}/perf
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
endif()
