# The renderer is an OBJECT library so that every algorithm's self-registration is linked into each
# executable (a static archive would drop the unreferenced registration objects).
add_custom_target(pathlab_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/version.cpp
          -P ${CMAKE_SOURCE_DIR}/cmake/gen_version.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/version.cpp
  COMMENT "Stamping the git revision")

# Image IO: the only code that uses OpenImageIO, a shared module loaded on first use (see
# image_io/oiio_module.cpp for why).
add_library(pathlab_imageio MODULE image_io/oiio_module.cpp)
target_include_directories(pathlab_imageio PRIVATE ${CMAKE_SOURCE_DIR}/renderer)
target_link_libraries(pathlab_imageio PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(pathlab_imageio PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
pathlab_sanitize(pathlab_imageio)

add_library(pathlab_renderer OBJECT
  accel.cpp
  adaptive.cpp
  camera.cpp
  config.cpp
  fileio.cpp
  film.cpp
  light_bvh.cpp
  light_bvh_build.cpp
  lights.cpp
  lights_build.cpp
  image_io/image_io.cpp
  material.cpp
  metadata.cpp
  progress.cpp
  render.cpp
  render_adaptive.cpp
  render_learning.cpp
  render_job.cpp
  sampling.cpp
  scene.cpp
  scene_loader.cpp
  stats.cpp
  samplers/independent.cpp
  samplers/registry.cpp
  samplers/sobol.cpp
  samplers/stratified.cpp
  algorithms/bdpt/bdpt.cpp
  algorithms/bdpt/bdpt_edges.cpp
  algorithms/bdpt/bdpt_subpaths.cpp
  algorithms/bdpt/bdpt_weights.cpp
  algorithms/bdpt/bdpt_photons.cpp
  algorithms/bdpt/camera_model.cpp
  algorithms/common.cpp
  algorithms/v0_brute.cpp
  algorithms/v0_5_roulette.cpp
  algorithms/v0_75_brdf.cpp
  algorithms/v1_0_direct.cpp
  algorithms/v1_0m_mis.cpp
  algorithms/v1_1_shared.cpp
  algorithms/splitting.cpp
  algorithms/guiding/dtree_density.cpp
  algorithms/guiding/guided.cpp
  algorithms/guiding/sd_tree.cpp
  ${CMAKE_BINARY_DIR}/generated/version.cpp)
add_dependencies(pathlab_renderer pathlab_version pathlab_imageio)
pathlab_precompile_headers(pathlab_renderer)
pathlab_sanitize(pathlab_renderer)
pathlab_fuzz_coverage(scene_loader.cpp config.cpp fileio.cpp)
target_compile_definitions(pathlab_renderer PRIVATE PATHLAB_IMAGE_MODULE="$<TARGET_FILE:pathlab_imageio>")
target_include_directories(pathlab_renderer PUBLIC ${CMAKE_SOURCE_DIR}/renderer ${PCG_INCLUDE_DIR})
target_link_libraries(pathlab_renderer PUBLIC
  embree Eigen3::Eigen nlohmann_json::nlohmann_json TBB::tbb tinyobjloader::tinyobjloader Threads::Threads ${CMAKE_DL_LIBS})
