#pragma once

namespace pathlab {
// The git revision of the build ("abc123def456", "-dirty" when tracked files differ), for result metadata.
const char* git_revision();
// For a "-dirty" build, the first 12 hex digits of the git hash of `git diff HEAD` (the uncommitted change
// the build was made from); "" for a clean one.
const char* git_diff_hash();
// Part of every reference cache key: bump it whenever rendered values change (CHANGELOG.md says what
// each algorithm changed).
inline constexpr const char* kRendererVersion = "0.8.6";
}  // namespace pathlab
