#include "metrics.h"

#include <cmath>
#include <stdexcept>

namespace pathlab::experiments {

ErrorMetrics compute_metrics(const std::vector<float>& image, const std::vector<float>& reference,
                             const std::vector<float>& reference_variance) {
  if (image.size() != reference.size() || image.empty() ||
      (!reference_variance.empty() && reference_variance.size() != reference.size()))
    throw std::invalid_argument("metrics: image and reference sizes differ");
  double se = 0, rel = 0, ae = 0, signed_err = 0, var = 0;
  for (std::size_t i = 0; i < image.size(); ++i) {
    const double x = image[i], r = reference[i], d = x - r;
    se += d * d;
    rel += d * d / ((r + 0.01) * (r + 0.01));
    ae += std::abs(d);
    signed_err += d;
    if (!reference_variance.empty()) var += reference_variance[i];
  }
  const double n = static_cast<double>(image.size());
  ErrorMetrics m;
  m.mse = se / n;
  m.rmse = std::sqrt(m.mse);
  m.relmse = rel / n;
  m.mae = ae / n;
  m.bias = signed_err / n;
  m.mse_corrected = m.mse - var / n;
  return m;
}

double student_t975(int dof) {
  // Two-sided 95% quantiles of Student's t (Abramowitz & Stegun, table 26.10).
  static const double t[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                             2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                             2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) return 0.0;
  if (dof <= 30) return t[dof - 1];
  if (dof <= 60) return 2.000 + (2.042 - 2.000) * (60.0 - dof) / 30.0;
  return 1.960;
}

MeanCi efficiency_ci95(const std::vector<double>& mse, const std::vector<double>& cost) {
  const std::size_t n = mse.size();
  double m = 0, c = 0;
  for (std::size_t i = 0; i < n; ++i) m += mse[i] / n, c += cost[i] / n;
  if (!(m > 0) || !(c > 0)) return {0.0, 0.0};
  const double e = 1.0 / (m * c);
  if (n < 2) return {e, 0.0};
  double vm = 0, vc = 0, cov = 0;
  for (std::size_t i = 0; i < n; ++i) {
    vm += (mse[i] - m) * (mse[i] - m);
    vc += (cost[i] - c) * (cost[i] - c);
    cov += (mse[i] - m) * (cost[i] - c);
  }
  const double k = 1.0 / ((n - 1.0) * n);  // sample (co)variances divided by n: those of the means
  const double var_log = std::max(0.0, vm * k / (m * m) + vc * k / (c * c) - 2.0 * cov * k / (m * c));
  return {e, e * student_t975(static_cast<int>(n) - 1) * std::sqrt(var_log)};
}

MeanCi mean_ci95(const std::vector<double>& values) {
  MeanCi out;
  if (values.empty()) return out;
  const double n = static_cast<double>(values.size());
  for (double v : values) out.mean += v;
  out.mean /= n;
  if (values.size() < 2) return out;
  double ss = 0;
  for (double v : values) ss += (v - out.mean) * (v - out.mean);
  out.half_width = student_t975(static_cast<int>(values.size()) - 1) * std::sqrt(ss / (n - 1.0) / n);
  return out;
}

}  // namespace pathlab::experiments
