# The pathlab binary: the command line over the two libraries. The layers are one-way: app/ uses
# experiments/ and renderer/, experiments/ uses renderer/, and renderer/ neither; each target sees only the
# include folders of what it links, and tests/layers.cmake checks the include lines.
add_executable(pathlab
  main.cpp
  analysis_commands.cpp
  bench_command.cpp
  catalog_commands.cpp
  experiment_command.cpp
  light_choice_command.cpp
  merge_command.cpp
  render_command.cpp
  slurm_command.cpp)
target_link_libraries(pathlab PRIVATE pathlab_bench pathlab_experiments pathlab_renderer CLI11::CLI11)
pathlab_precompile_headers(pathlab <CLI/CLI.hpp>)
target_compile_definitions(pathlab PRIVATE
  PATHLAB_ANALYSIS_DIR="${CMAKE_SOURCE_DIR}/analysis"
  PATHLAB_PYTHON_DIR="${CMAKE_BINARY_DIR}/python")
set_target_properties(pathlab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
