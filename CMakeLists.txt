cmake_minimum_required(VERSION 3.25)
# The version that results carry is kRendererVersion (renderer/version.h), part of every reference cache key.
project(pathlab LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(PATHLAB_NATIVE "Compile with -march=native (binaries are then not portable)" OFF)
option(PATHLAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PATHLAB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PATHLAB_BUILD_BENCHMARKS "Build the Google Benchmark kernels" ON)
option(PATHLAB_BUILD_APP "Build the pathlab command (the tests run it)" ON)
option(PATHLAB_FUZZ "Build the libFuzzer targets (clang; instruments everything for coverage)" OFF)
option(PATHLAB_BUILD_PYTHON "Build the Python module (pybind11; not with the sanitizers or the fuzzers)" ON)

add_compile_options(-Wall -Wextra -Werror)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports false -Wrestrict, -Wstringop-overflow and -Warray-bounds positives inside libstdc++'s
  # string concatenation at -O3 (GCC bugs 105329 and 105651), the last two once the standard headers are
  # precompiled. The sanitizer builds (clang) keep all three.
  add_compile_options(-Wno-restrict -Wno-stringop-overflow -Wno-array-bounds)
endif()
if(PATHLAB_NATIVE)
  add_compile_options(-march=native)
endif()
# The sanitizers instrument the code under test, the two libraries (pathlab_sanitize); the test programs and
# the command line link their runtime but are compiled without them, as is code they only drive (their own
# memory and UB errors would be the tests', and instrumenting them doubled the build).
if(PATHLAB_FUZZ AND NOT PATHLAB_SANITIZE)
  message(FATAL_ERROR "PATHLAB_FUZZ needs PATHLAB_SANITIZE: the fuzzers run the sanitized libraries")
endif()
if(PATHLAB_SANITIZE)
  set(PATHLAB_SANITIZE_OPTIONS -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# The coverage the fuzzers' search follows (libFuzzer's -fsanitize=fuzzer-no-link instrumentation, named
# directly so that the libraries' precompiled headers still apply): only the readers of files, whose
# branches the fuzzers are to find, so that the tests of the same build run at the sanitizers' speed.
set(PATHLAB_FUZZ_COVERAGE -fsanitize-coverage=inline-8bit-counters,indirect-calls,trace-cmp,pc-table)
function(pathlab_sanitize target)
  if(PATHLAB_SANITIZE)
    target_compile_options(${target} PRIVATE ${PATHLAB_SANITIZE_OPTIONS})
  endif()
endfunction()
# pathlab_fuzz_coverage(SOURCE...): the sources of the current directory the fuzzers' search covers.
function(pathlab_fuzz_coverage)
  if(PATHLAB_FUZZ)
    set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "${PATHLAB_FUZZ_COVERAGE}")
  endif()
endfunction()

# Every dependency comes from a Debian package (see ./pathlab for the list).
find_package(embree 3 REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIOConfig lists /usr/include/opencv4 (from the optional OpenCV plugin) among its
# include directories even when OpenCV is not installed; drop include paths that do not exist.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
set(_oiio_inc_ok "")
foreach(_d IN LISTS _oiio_inc)
  if(EXISTS "${_d}")
    list(APPEND _oiio_inc_ok "${_d}")
  endif()
endforeach()
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_inc_ok}")
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(Threads REQUIRED)
find_path(PCG_INCLUDE_DIR pcg_random.hpp REQUIRED)
include(cmake/precompiled_headers.cmake)

add_subdirectory(renderer)
add_subdirectory(experiments)

if(PATHLAB_BUILD_TESTS AND NOT PATHLAB_BUILD_APP)
  message(FATAL_ERROR "PATHLAB_BUILD_TESTS needs PATHLAB_BUILD_APP: the tests run the pathlab command")
endif()
if(PATHLAB_BUILD_APP)
  add_subdirectory(benchmarks/bench)
  add_subdirectory(app)
endif()
if(PATHLAB_BUILD_PYTHON AND NOT PATHLAB_SANITIZE AND NOT PATHLAB_FUZZ)
  add_subdirectory(python)
endif()

if(PATHLAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(PATHLAB_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(PATHLAB_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()
