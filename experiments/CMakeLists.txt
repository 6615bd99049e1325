add_library(pathlab_experiments STATIC
  assembly.cpp
  catalog.cpp
  check_config.cpp
  columns.cpp
  csv.cpp
  driver.cpp
  executor.cpp
  experiment_config.cpp
  experiment_keys.cpp
  hash.cpp
  light_choice.cpp
  metrics.cpp
  plan.cpp
  reference.cpp
  registration.cpp
  region_means.cpp
  slurm.cpp
  summary.cpp)
target_include_directories(pathlab_experiments PUBLIC ${CMAKE_SOURCE_DIR}/experiments)
target_link_libraries(pathlab_experiments PUBLIC pathlab_renderer)
pathlab_precompile_headers(pathlab_experiments)
pathlab_sanitize(pathlab_experiments)
pathlab_fuzz_coverage(experiment_config.cpp check_config.cpp assembly.cpp driver.cpp plan.cpp csv.cpp)
