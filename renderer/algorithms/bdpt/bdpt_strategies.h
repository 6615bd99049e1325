// bdpt's strategies as a table (Bdpt::radiance evaluates a camera sample's (s, t) by it): Veach's four kinds,
// s = 0, t = 1, s = 1 and the inner connections, with this implementation's replacements of one strategy by
// another written in the rows they change.
#pragma once

#include "bdpt.h"

namespace pathlab::algorithms::bdpt {

// What one camera sample evaluates (Bdpt::radiance): its inner connections, if drawn; light tracing, unless the
// camera is a delta (the point pixel filter); and this implementation's two replacements of a strategy by
// another: light_edges' (1, 1) for (0, 2) (light_edge: the light point lands in an edge pixel; own_edge: the
// sample's pixel is one) and the photon map's estimate for s = 0 on the paths it covers (photons).
struct SampleStrategies {
  bool inner = false, light_tracing = false, light_edge = false, own_edge = false, photons = false;
};

// The strategies (s, t) by kind, a row each: which (s, t) are of the kind, and whether a sample evaluates one
// (z: the camera subpath; sds_prefix: its prefix z_0..z_{t-1} is one of the photon map's paths, every edge
// with a delta end and an inner vertex that is not delta).
struct StrategyKind {
  bool (*is)(int s, int t);
  bool (*evaluated)(const SampleStrategies& x, const Vertex* z, int s, int t, bool sds_prefix);
};
inline constexpr StrategyKind kStrategyKinds[] = {
    // s = 0, the camera subpath on an emitter: in an edge pixel (1, 1) replaces (0, 2) on a surface (the
    // background has no (1, 1): a camera ray that escapes keeps its weight 1); the photon map replaces it on
    // the paths it covers.
    {[](int s, int t) { return s == 0 && t >= 2; },
     [](const SampleStrategies& x, const Vertex* z, int, int t, bool sds_prefix) {
       return !(t == 2 && x.own_edge && z[1].kind == Vertex::Kind::Surface) && !(x.photons && sds_prefix);
     }},
    // t = 1, light tracing (splatted): (1, 1) only as light_edges' replacement.
    {[](int s, int t) { return t == 1 && s >= 1; }, [](const SampleStrategies& x, const Vertex*, int s, int,
                                                       bool) { return x.light_tracing && (s >= 2 || x.light_edge); }},
    // s = 1, t >= 2, a luminaire sample from the camera vertex: always.
    {[](int s, int t) { return s == 1 && t >= 2; },
     [](const SampleStrategies&, const Vertex*, int, int, bool) { return true; }},
    // s, t >= 2, the inner connections: when drawn (inner_connections).
    {[](int s, int t) { return s >= 2 && t >= 2; },
     [](const SampleStrategies& x, const Vertex*, int, int, bool) { return x.inner; }},
};

// Whether a sample evaluates strategy (s, t); (0, 1), the pinhole alone, is none.
inline bool evaluates(const SampleStrategies& x, const Vertex* z, int s, int t, bool sds_prefix) {
  for (const StrategyKind& kind : kStrategyKinds)
    if (kind.is(s, t)) return kind.evaluated(x, z, s, t, sds_prefix);
  return false;
}

}  // namespace pathlab::algorithms::bdpt
