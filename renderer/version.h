#pragma once

namespace pathlab {
// The git revision of the build ("abc123def456", "-dirty" when tracked files differ), for result metadata.
const char* git_revision();
inline constexpr const char* kRendererVersion = "0.1.0";
}  // namespace pathlab
