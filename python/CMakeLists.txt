# The Python package: BUILD/python/pathlab/ holds __init__.py and the extension _pathlab (pybind11), so that
# PYTHONPATH=BUILD/python (what `./pathlab python` sets) makes `import pathlab` work. The extension links the
# renderer and the experiment driver, so they are compiled as position-independent code.
# Debian's interpreter, which has numpy and which the launcher runs (not a pyenv or virtualenv shim on PATH).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG)
if(NOT pybind11_FOUND OR NOT Python_FOUND)
  message(STATUS "pybind11 or the Python headers not found (Debian: pybind11-dev, python3-dev): no Python module")
  return()
endif()
set_target_properties(pathlab_renderer pathlab_experiments PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # Calls within the libraries stay direct, as in a position-dependent build (no symbol interposition).
  target_compile_options(pathlab_renderer PRIVATE -fno-semantic-interposition)
  target_compile_options(pathlab_experiments PRIVATE -fno-semantic-interposition)
endif()
# pybind11 adds link-time optimisation unless this is defined; the libraries it links are not LTO objects, so it
# would only slow the link.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(pathlab_python module.cpp)
set_target_properties(pathlab_python PROPERTIES OUTPUT_NAME _pathlab
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/pathlab)
# The renderer directly: its objects (each algorithm's and sampler's self-registration) are linked only into
# a direct consumer.
target_link_libraries(pathlab_python PRIVATE pathlab_renderer pathlab_experiments)
configure_file(pathlab/__init__.py ${CMAKE_BINARY_DIR}/python/pathlab/__init__.py COPYONLY)
# Its types: the extension's stub and the marker that the package is typed (PEP 561).
configure_file(pathlab/_pathlab.pyi ${CMAKE_BINARY_DIR}/python/pathlab/_pathlab.pyi COPYONLY)
configure_file(pathlab/py.typed ${CMAKE_BINARY_DIR}/python/pathlab/py.typed COPYONLY)
# Where this build's sources (analysis/, for Results.check) and command are.
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/python/pathlab/_build.py
     CONTENT "SOURCE_DIR = \"${CMAKE_SOURCE_DIR}\"\nPATHLAB_EXE = \"$<TARGET_FILE:pathlab>\"\n")
