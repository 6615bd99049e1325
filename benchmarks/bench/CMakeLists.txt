# `pathlab bench` (bench.h): a library of the pathlab binary, built with it (benchmarks/CMakeLists.txt, the
# Google Benchmark kernels, is built only with PATHLAB_BUILD_BENCHMARKS).
add_library(pathlab_bench STATIC bench.cpp probes.cpp report.cpp timing.cpp)
target_include_directories(pathlab_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pathlab_bench PUBLIC pathlab_experiments pathlab_renderer)
pathlab_sanitize(pathlab_bench)
