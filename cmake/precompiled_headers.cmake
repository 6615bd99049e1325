# Precompiled headers. Most translation units parse the same third-party and standard headers through
# renderer/math.h (Eigen), renderer/config.h (nlohmann/json) and the standard library: on a Zen 1 core that
# parse is about 11 s of the 23 s that experiments/driver.cpp takes at -O3. Each target precompiles the list
# once (its own copy: the targets' compile definitions differ) and every source of the target includes it first.
# pcg_random.hpp stays out: pcg_extras.hpp expands __DATE__ and __TIME__, which a precompiled header may not.
option(PATHLAB_PCH "Precompile the common third-party and standard headers" ON)

set(PATHLAB_PCH_HEADERS
  <algorithm> <array> <atomic> <chrono> <cmath> <cstdint> <cstdlib> <cstring> <filesystem> <fstream>
  <functional> <iostream> <map> <memory> <optional> <set> <sstream> <stdexcept> <string> <vector>
  <Eigen/Core> <Eigen/Geometry> <nlohmann/json.hpp>)

# pathlab_precompile_headers(TARGET [HEADER...]): the common list and the target's own extra headers.
function(pathlab_precompile_headers target)
  if(PATHLAB_PCH)
    target_precompile_headers(${target} PRIVATE ${PATHLAB_PCH_HEADERS} ${ARGN})
  endif()
endfunction()
