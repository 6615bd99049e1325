// The light BVH's queries (light_bvh.h): the importances of a node's children, four lanes at a time, the
// descent that chooses a light, and the probability of a given light.
#include "light_bvh.h"

#include <immintrin.h>

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace pathlab {

namespace {
// Four lanes of single precision (SSE2, part of every x86-64 processor): a lane-wise selection by a mask
// (all ones or all zeros per lane), and |x|.
using F4 = __m128;
F4 select(F4 mask, F4 a, F4 b) { return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b)); }
F4 abs(F4 x) { return _mm_andnot_ps(_mm_set1_ps(-0.0f), x); }
F4 load(const float* x) { return _mm_loadu_ps(x); }
// The lanes' box corners relative to p: lo[a][h..h+3] - p[a] and hi[a][h..h+3] - p[a], shared by both box tests.
struct Corners {
  F4 lo[3], hi[3];
};
template <int W>
Corners corners(const float (&lo)[3][W], const float (&hi)[3][W], int h, const F4 p[3]) {
  Corners c;
  for (int a = 0; a < 3; ++a) {
    c.lo[a] = _mm_sub_ps(load(lo[a] + h), p[a]);
    c.hi[a] = _mm_sub_ps(load(hi[a] + h), p[a]);
  }
  return c;
}
// v.(c - p) over the corner c of the lanes' boxes farthest along v (v in lanes), with the sum of its terms'
// magnitudes. Along each axis the farther corner's term is the larger of v (hi - p) and v (lo - p): the same
// rounded product the corner chosen by the sign of v would give (hi - p >= lo - p, and a product with v keeps
// or reverses that order), so the maximum is that term exactly, in three operations instead of six.
void farthest_along(const F4 v[3], const Corners& c, F4& dot, F4& mag) {
  F4 t[3];
  for (int a = 0; a < 3; ++a) t[a] = _mm_max_ps(_mm_mul_ps(v[a], c.hi[a]), _mm_mul_ps(v[a], c.lo[a]));
  dot = _mm_add_ps(_mm_add_ps(t[0], t[1]), t[2]);
  mag = _mm_add_ps(_mm_add_ps(abs(t[0]), abs(t[1])), abs(t[2]));
}
}  // namespace

// The importance I of the file comment, four lanes at a time, each four one chain of SSE2 operations (no
// branch; lanes past the node's children are 0). The box tests compare v.(c - p), over the corner c farthest
// along v, against -2^-21 times the sum of its terms' magnitudes, which bounds its rounding error (three
// products of a difference, summed: under 6 units of 2^-24 each), so a box is declared behind only when it
// truly is. Inside a child's bounding sphere every angle's lower bound is 0 and I = phi / max(d^2, r^2 / 4).
// With relative powers (<= 1) and squared distances held at or above FLT_MIN, I stays finite. Each operation rounds as its
// scalar form would (IEEE single precision), so the result is the same on every x86-64 processor.
void LightBvh::importances(const Node& nd, const Vec3& p, const Vec3& n, bool has_normal, float out[kWidth]) {
  for (int h = 0; h < kWidth; h += 4) {
    if (h >= nd.count) {
      _mm_storeu_ps(out + h, _mm_setzero_ps());
      continue;
    }
    importances4(nd, h, p, n, has_normal, out + h);
  }
}

// Lanes h to h + 3 of importances().
void LightBvh::importances4(const Node& nd, int h, const Vec3& p, const Vec3& n, bool has_normal, float out[4]) {
  const F4 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), margin = _mm_set1_ps(-0x1p-21f);
  const F4 pv[3] = {_mm_set1_ps(p.x()), _mm_set1_ps(p.y()), _mm_set1_ps(p.z())};
  const F4 nv[3] = {_mm_set1_ps(n.x()), _mm_set1_ps(n.y()), _mm_set1_ps(n.z())};
  const F4 w[3] = {load(nd.w[0] + h), load(nd.w[1] + h), load(nd.w[2] + h)};
  // The back-side test: -w.(c - p) over the corner farthest along -w, where every normal is w.
  const F4 back[3] = {_mm_sub_ps(zero, w[0]), _mm_sub_ps(zero, w[1]), _mm_sub_ps(zero, w[2])};
  const Corners box = corners(nd.lo, nd.hi, h, pv);
  F4 dot, mag;
  farthest_along(back, box, dot, mag);
  const F4 behind =
      _mm_and_ps(_mm_cmpgt_ps(load(nd.one_direction + h), zero), _mm_cmple_ps(dot, _mm_mul_ps(margin, mag)));
  // The horizon test: n.(c - p) over the corner farthest along n.
  farthest_along(nv, box, dot, mag);
  const F4 has_n = has_normal ? _mm_castsi128_ps(_mm_set1_epi32(-1)) : zero;
  const F4 below = _mm_and_ps(has_n, _mm_cmple_ps(dot, _mm_mul_ps(margin, mag)));
  const F4 d[3] = {_mm_sub_ps(pv[0], load(nd.centre[0] + h)), _mm_sub_ps(pv[1], load(nd.centre[1] + h)),
                   _mm_sub_ps(pv[2], load(nd.centre[2] + h))};
  auto dot3 = [](const F4 a[3], const F4 b[3]) {
    return _mm_add_ps(_mm_add_ps(_mm_mul_ps(a[0], b[0]), _mm_mul_ps(a[1], b[1])), _mm_mul_ps(a[2], b[2]));
  };
  auto clamp1 = [&](F4 x) { return _mm_min_ps(_mm_max_ps(x, _mm_set1_ps(-1.0f)), one); };
  // sin or cos of an angle from its leg q: sqrt(|d|^2 - q^2) / |d|, each square root independent of the
  // others (they overlap in the pipeline rather than wait on one another)
  auto leg = [&](F4 dd, F4 q2, F4 inv_d) {
    return _mm_min_ps(_mm_mul_ps(_mm_sqrt_ps(_mm_max_ps(_mm_sub_ps(dd, q2), zero)), inv_d), one);
  };
  const F4 dd = _mm_max_ps(dot3(d, d), _mm_set1_ps(FLT_MIN));
  const F4 r2 = load(nd.r2 + h), wd = dot3(w, d), ndot = dot3(nv, d);
  const F4 inside = _mm_cmple_ps(dd, r2);
  const F4 inv_d = _mm_div_ps(one, _mm_sqrt_ps(dd));
  const F4 sin_b = _mm_min_ps(_mm_mul_ps(load(nd.r + h), inv_d), one);  // theta_b: sin = r / d
  const F4 cos_b = leg(dd, r2, inv_d);
  const F4 cos_w = clamp1(_mm_mul_ps(wd, inv_d));  // theta_w
  const F4 sin_w = leg(dd, _mm_mul_ps(wd, wd), inv_d);
  // theta_o + theta_b, at most pi (a + b <= pi exactly when cos b >= -cos a)
  const F4 cos_o = load(nd.cos_o + h), sin_o = load(nd.sin_o + h);
  const F4 over_pi = _mm_cmplt_ps(cos_b, _mm_sub_ps(zero, cos_o));
  const F4 sum_c = select(over_pi, _mm_set1_ps(-1.0f), _mm_sub_ps(_mm_mul_ps(cos_o, cos_b), _mm_mul_ps(sin_o, sin_b)));
  const F4 sum_s = select(over_pi, zero, _mm_add_ps(_mm_mul_ps(sin_o, cos_b), _mm_mul_ps(cos_o, sin_b)));
  // theta' = max(theta_w - (theta_o + theta_b), 0) (a <= b exactly when cos a >= cos b)
  const F4 emit =
      select(_mm_cmpge_ps(cos_w, sum_c), one, _mm_add_ps(_mm_mul_ps(cos_w, sum_c), _mm_mul_ps(sin_w, sum_s)));
  // theta_i' = max(theta_i - theta_b, 0)
  const F4 cos_i = clamp1(_mm_sub_ps(zero, _mm_mul_ps(ndot, inv_d)));
  const F4 sin_i = leg(dd, _mm_mul_ps(ndot, ndot), inv_d);
  const F4 in = select(
      has_n, select(_mm_cmpge_ps(cos_i, cos_b), one, _mm_add_ps(_mm_mul_ps(cos_i, cos_b), _mm_mul_ps(sin_i, sin_b))),
      one);
  const F4 phi = load(nd.phi + h);
  const F4 outside = _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(phi, emit), _mm_mul_ps(inv_d, inv_d)), in);
  const F4 culled = _mm_or_ps(_mm_cmpngt_ps(emit, load(nd.cos_e + h)), _mm_and_ps(has_n, _mm_cmpngt_ps(in, zero)));
  const F4 near = _mm_mul_ps(phi, _mm_min_ps(_mm_mul_ps(inv_d, inv_d), load(nd.inv_near + h)));
  const F4 value = select(inside, near, _mm_andnot_ps(culled, outside));
  const F4 none = _mm_or_ps(_mm_cmpngt_ps(phi, zero), _mm_or_ps(behind, below));
  _mm_storeu_ps(out, _mm_andnot_ps(none, value));
}

std::optional<LightBvh::Choice> LightBvh::sample(const Vec3& p, const Vec3& n, double& u) const {
  if (m_single) return Choice{*m_single, 1.0};
  if (m_nodes.empty()) return std::nullopt;
  const bool has_normal = n.squaredNorm() > 0.0f;
  std::uint32_t at = 0;
  double pmf = 1.0;
  for (;;) {
    const Node& node = m_nodes[at];
    float imp[kWidth];
    importances(node, p, n, has_normal, imp);
    double below[kWidth], total = 0.0;  // below[k]: the importances of lanes 0 to k
    for (int k = 0; k < kWidth; ++k) below[k] = total += imp[k];
    if (!(total > 0.0) || !std::isfinite(total)) return std::nullopt;
    // The child whose interval of [0, total) holds u total: the first lane whose running sum exceeds it (so of
    // nonzero importance), found without a branch; where rounding leaves u total past the last interval, the
    // last child of nonzero importance.
    const double target = u * total;
    int chosen = 0;
    for (int k = 0; k < kWidth; ++k) chosen += below[k] <= target ? 1 : 0;
    if (chosen == kWidth)
      for (chosen = node.count - 1; chosen > 0 && !(imp[chosen] > 0.0f);) --chosen;
    const double start = chosen > 0 ? below[chosen - 1] : 0.0;
    u = std::clamp((target - start) / imp[chosen], 0.0, 0x1.fffffffffffffp-1);
    pmf *= imp[chosen] / total;
    if (node.leaf[chosen]) return Choice{node.child[chosen], pmf};
    at = node.child[chosen];
  }
}

double LightBvh::pmf(const Vec3& p, const Vec3& n, std::uint32_t id) const {
  if (id >= m_in_tree.size() || !m_in_tree[id]) return 0.0;
  if (m_single) return 1.0;
  const bool has_normal = n.squaredNorm() > 0.0f;
  // The light's path, from its node up to the root, then the choices along it from the root down, as
  // sample() makes them.
  std::uint32_t path_node[kMaxLevels];
  int path_lane[kMaxLevels], levels = 0;
  for (std::uint32_t at = m_place[id].node, lane = m_place[id].lane;; ++levels) {
    path_node[levels] = at;
    path_lane[levels] = static_cast<int>(lane);
    if (at == 0) break;
    lane = static_cast<std::uint32_t>(m_nodes[at].parent_lane);
    at = m_nodes[at].parent;
  }
  double pmf = 1.0;
  for (int level = levels; level >= 0; --level) {
    const Node& node = m_nodes[path_node[level]];
    float imp[kWidth];
    importances(node, p, n, has_normal, imp);
    double total = 0.0;
    for (int k = 0; k < kWidth; ++k) total += imp[k];
    const int k = path_lane[level];
    if (!(total > 0.0) || !std::isfinite(total) || !(imp[k] > 0.0f)) return 0.0;
    pmf *= imp[k] / total;
  }
  return pmf;
}

}  // namespace pathlab
