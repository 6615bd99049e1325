#include "test_util.h"

#include <gtest/gtest.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "config.h"

namespace pathlab::test {

std::vector<std::string> algorithms() { return Algorithms::names(); }

std::vector<std::string> unbiased_algorithms() {
  std::vector<std::string> out;
  for (const auto& [name, info] : Algorithms::entries())
    if (info.traits.unbiased) out.push_back(name);
  return out;
}

json test_params(const std::string& algorithm, int max_depth) {
  return Algorithms::info(algorithm).traits.unbiased ? json::object() : json{{"max_depth", max_depth}};
}

std::string gtest_name(std::string name) {
  for (auto& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name;
}

SceneDesc furnace_desc(float albedo, float Le, int resolution) {
  SceneDesc d;
  d.width = d.height = resolution;
  d.materials = {Material::diffuse(Color::Constant(albedo))};
  // Cube [-1, 1]^3; each face wound so that its normal points inward (the emitting side).
  const std::array<Vec3, 8> v = {Vec3(-1, -1, -1), Vec3(1, -1, -1), Vec3(1, 1, -1), Vec3(-1, 1, -1),
                                 Vec3(-1, -1, 1),  Vec3(1, -1, 1),  Vec3(1, 1, 1),  Vec3(-1, 1, 1)};
  ShapeDesc box;
  box.name = "furnace";
  box.positions.assign(v.begin(), v.end());
  // Quads (a, b, c, e) listed counter-clockwise as seen from inside.
  const std::array<std::array<std::uint32_t, 4>, 6> faces = {
      {{0, 1, 2, 3}, {4, 7, 6, 5}, {0, 4, 5, 1}, {3, 2, 6, 7}, {0, 3, 7, 4}, {1, 5, 6, 2}}};
  for (const auto& f : faces) box.indices.insert(box.indices.end(), {f[0], f[1], f[2], f[0], f[2], f[3]});
  box.emission = Color::Constant(Le);
  d.shapes = {box};
  d.camera = Camera(Vec3(0.1f, 0.05f, 0.0f), Vec3(0.3f, 0.1f, 1.0f), Vec3::UnitY(), 70.0f);
  d.analytic_radiance = Color::Constant(Le / (1.0f - albedo));
  return d;
}

RenderResult render_scene(const Scene& scene, const std::string& algorithm, const json& params, std::uint32_t spp,
                          std::uint64_t seed, int threads, const std::string& sampler, bool point_filter) {
  auto made = Algorithms::make(algorithm, params, "test");
  RenderResult r{make_film(scene), RenderStats()};
  RenderSettings st;
  st.spp = spp;
  st.seed = seed;
  st.threads = threads;
  st.sampler = SamplerSpec{sampler, json::object()};
  if (point_filter) st.filter = RenderSettings::PixelFilter::Point;
  r.stats = render(scene, *made, st, r.film);
  return r;
}

MeanEstimate image_mean(const Film& film) {
  double sum = 0.0, var = 0.0;
  const double n = static_cast<double>(film.pixel_count()) * 3.0;
  for (std::size_t p = 0; p < film.pixel_count(); ++p) {
    sum += film.mean(p).sum();
    var += film.variance_of_mean(p).sum();
  }
  // Channels of one pixel are correlated (grey scenes: identical), so bound the variance by treating
  // the three channels as one: Var(mean) <= (1/n^2) * 3 * sum of channel variances.
  return {sum / n, std::sqrt(3.0 * var) / n};
}

std::filesystem::path scratch_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / ("pathlab_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int run_command(const std::string& command, std::string* output) {
  std::string cmd = command + " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return -1;
  std::string out;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  const int status = ::pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

ChiSquareResult chi_square(const std::vector<double>& observed, const std::vector<double>& expected) {
  double chi2 = 0.0, pool_o = 0.0, pool_e = 0.0;
  int bins = 0;
  for (std::size_t i = 0; i < observed.size(); ++i) {
    if (expected[i] < 5.0) {
      pool_o += observed[i];
      pool_e += expected[i];
      continue;
    }
    chi2 += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
    ++bins;
  }
  if (pool_e >= 5.0) {
    chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
    ++bins;
  } else if (pool_o > 0.0 && pool_e < 1e-3 * pool_o) {
    chi2 = 1e30;  // samples where the density says there should be none
  } else if (bins > 0) {
    ++bins;  // the pooled remainder is tiny: fold it in without a term
  }
  const int dof = std::max(1, bins - 1);
  return {chi2, dof, chi2_sf(chi2, dof)};
}

ChiSquareResult chi_square_directions(const std::function<std::optional<Vec3>()>& sample,
                                      const std::function<double(const Vec3&)>& pdf, const Vec3& axis, double theta_max,
                                      int samples, int n_theta, int n_phi) {
  const Frame frame(axis.normalized());
  const double omc_max = 1.0 - std::cos(theta_max);  // bins are uniform in 1 - cos(theta)
  const int bins = n_theta * n_phi;
  std::vector<double> observed(bins + 1, 0.0), expected(bins + 1, 0.0);
  for (int i = 0; i < samples; ++i) {
    const auto w = sample();
    if (!w) {
      observed[bins] += 1;
      continue;
    }
    const Vec3 l = frame.to_local(*w);
    const double theta =
        std::atan2(std::hypot(static_cast<double>(l.x()), static_cast<double>(l.y())), static_cast<double>(l.z()));
    const double omc = 2.0 * std::sin(0.5 * theta) * std::sin(0.5 * theta);
    if (theta > theta_max) {
      observed[bins] += 1;
      continue;
    }
    double phi = std::atan2(static_cast<double>(l.y()), static_cast<double>(l.x()));
    if (phi < 0) phi += 2.0 * M_PI;
    const int it = std::min(n_theta - 1, static_cast<int>(omc / omc_max * n_theta));
    const int ip = std::min(n_phi - 1, static_cast<int>(phi / (2.0 * M_PI) * n_phi));
    observed[it * n_phi + ip] += 1;
  }
  // 6-point Gauss-Legendre on each bin in (1 - cos theta, phi), where d omega = d(1 - cos) d phi.
  static const double x[6] = {-0.9324695142, -0.6612093865, -0.2386191861, 0.2386191861, 0.6612093865, 0.9324695142};
  static const double wq[6] = {0.1713244924, 0.3607615730, 0.4679139346, 0.4679139346, 0.3607615730, 0.1713244924};
  // Each bin is split into 4 x 4 cells so that a discontinuity of the pdf (the horizon cutting a lobe)
  // costs little accuracy.
  constexpr int kSub = 12;
  double inside = 0.0;
  for (int it = 0; it < n_theta; ++it)
    for (int ip = 0; ip < n_phi; ++ip) {
      double integral = 0.0;
      for (int si = 0; si < kSub; ++si)
        for (int sj = 0; sj < kSub; ++sj) {
          const double a0 = omc_max * (it * kSub + si) / (n_theta * kSub),
                       a1 = omc_max * (it * kSub + si + 1) / (n_theta * kSub);
          const double p0 = 2.0 * M_PI * (ip * kSub + sj) / (n_phi * kSub),
                       p1 = 2.0 * M_PI * (ip * kSub + sj + 1) / (n_phi * kSub);
          double cell = 0.0;
          for (int i = 0; i < 6; ++i)
            for (int j = 0; j < 6; ++j) {
              const double omc = 0.5 * (a0 + a1) + 0.5 * (a1 - a0) * x[i];
              const double phi = 0.5 * (p0 + p1) + 0.5 * (p1 - p0) * x[j];
              const double cos_t = 1.0 - omc, sin_t = std::sqrt(std::max(0.0, omc * (2.0 - omc)));
              const Vec3 l(static_cast<float>(sin_t * std::cos(phi)), static_cast<float>(sin_t * std::sin(phi)),
                           static_cast<float>(cos_t));
              cell += wq[i] * wq[j] * pdf(frame.to_world(l));
            }
          integral += cell * 0.25 * (a1 - a0) * (p1 - p0);
        }
      expected[it * n_phi + ip] = integral * samples;
      inside += integral;
    }
  expected[bins] = std::max(0.0, 1.0 - inside) * samples;
  return chi_square(observed, expected);
}

std::size_t expect_corpus_rejected(const std::string& dir, const std::string& expected_file,
                                   const std::function<void(const std::string&)>& load) {
  const json expected = load_json_file(expected_file);
  for (auto it = expected.begin(); it != expected.end(); ++it) {
    const std::string file = dir + "/" + it.key();
    try {
      load(file);
      ADD_FAILURE() << it.key() << " was accepted";
    } catch (const ConfigError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(file, 0), 0u) << msg;
      EXPECT_NE(msg.find(it.value().get<std::string>()), std::string::npos) << it.key() << ": " << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
  return expected.size();
}

double sidak(double alpha, double tests) { return 1.0 - std::pow(1.0 - alpha, 1.0 / tests); }

namespace {
// Regularised upper incomplete gamma Q(s, x) by series / continued fraction (Numerical Recipes 6.2).
double gamma_q(double s, double x) {
  if (x <= 0.0) return 1.0;
  const double gln = std::lgamma(s);
  if (x < s + 1.0) {
    double sum = 1.0 / s, del = sum, ap = s;
    for (int n = 0; n < 10000; ++n) {
      ap += 1.0;
      del *= x / ap;
      sum += del;
      if (std::abs(del) < std::abs(sum) * 1e-15) break;
    }
    return 1.0 - sum * std::exp(-x + s * std::log(x) - gln);
  }
  double b = x + 1.0 - s, c = 1.0 / 1e-300, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - s);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < 1e-300) d = 1e-300;
    c = b + an / c;
    if (std::abs(c) < 1e-300) c = 1e-300;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-15) break;
  }
  return std::exp(-x + s * std::log(x) - gln) * h;
}
}  // namespace

double chi2_sf(double x, double k) { return gamma_q(0.5 * k, 0.5 * x); }
double normal_two_sided(double z) { return std::erfc(std::abs(z) / std::sqrt(2.0)); }

// 1 - integral of Student's t density over [-|t|, |t|], by Simpson's rule on 4000 intervals (the density is
// smooth and the tests use |t| < 100, so the rule is exact to far below the significance levels used).
double student_two_sided(double t, double dof) {
  const double a = std::abs(t);
  if (!(a > 0.0)) return 1.0;
  const double c = std::exp(std::lgamma(0.5 * (dof + 1.0)) - std::lgamma(0.5 * dof)) / std::sqrt(dof * M_PI);
  auto f = [&](double x) { return c * std::pow(1.0 + x * x / dof, -0.5 * (dof + 1.0)); };
  const int n = 4000;
  const double h = a / n;
  double sum = f(0.0) + f(a);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * f(i * h);
  return std::max(0.0, 1.0 - 2.0 * sum * h / 3.0);
}

PixelZTest pixel_z_test(const Film& film, const Film& reference, double alpha,
                        const std::function<bool(std::size_t)>& include) {
  PixelZTest out;
  for (std::size_t p = 0; p < film.pixel_count(); ++p) {
    if (include && !include(p)) continue;
    bool ok = true;
    for (int c = 0; c < 3; ++c) {
      const double a = film.mean(p)[c], b = reference.mean(p)[c];
      const double var = film.variance_of_mean(p)[c] + reference.variance_of_mean(p)[c];
      if (var == 0.0) {
        ok = ok && std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b));
        continue;
      }
      ok = ok && normal_two_sided((a - b) / std::sqrt(var)) > alpha;
    }
    if (!ok) {
      ++out.failed;
      std::ostringstream os;
      os << "\n  pixel " << p << ": " << film.mean(p).transpose() << " vs reference " << reference.mean(p).transpose();
      out.report += os.str();
    }
  }
  return out;
}

}  // namespace pathlab::test
