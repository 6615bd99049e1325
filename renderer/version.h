#pragma once

namespace pathlab {
// The git revision of the build ("abc123def456", "-dirty" when tracked files differ), for result metadata.
const char* git_revision();
// Part of every reference cache key: bump it whenever rendered values change. 0.2.0: camera rays traced
// in Embree packets (sphere hits differ from 0.1.0 in the last bits). 0.3.0: cosine-weighted directions
// through a polynomial sin and cos (within 6.6e-8 of the exact values). 0.4.0: fewer divisions and
// square roots (one division in triangle-light sampling, no renormalisation of BRDF-sampled directions,
// 1/q multiplied in the roulette, Cephes' sin and cos polynomials, z of the cosine map from its radius).
// 0.5.0: a triangle light's density from one formula for sampled and hit directions (light_pdf took two
// divisions and the hit's normal), camera rays from a raster map folded once per render.
inline constexpr const char* kRendererVersion = "0.5.0";
}  // namespace pathlab
