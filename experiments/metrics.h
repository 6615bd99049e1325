// Error metrics of an image against a reference, over all pixels and channels:
//   MSE = mean (x - r)^2, RMSE = sqrt(MSE), relMSE = mean (x - r)^2 / (r + 0.01)^2 (pbrt-v4's form),
//   MAE = mean |x - r|, bias = mean (x - r) (the mean signed error, a bias estimate), and
//   MSE_corrected = MSE - mean Var[r] (the reference's own noise removed: E[(x - r)^2] = E[(x - L)^2] + Var[r]
//   for an unbiased reference r independent of x).
#pragma once

#include <vector>

namespace pathlab::experiments {

struct ErrorMetrics {
  double mse = 0, rmse = 0, relmse = 0, mae = 0, bias = 0, mse_corrected = 0;
};

// `image` and `reference` are RGB floats of equal size; `reference_variance` the per-pixel variance of
// the reference's mean (empty: an exact, analytic reference).
ErrorMetrics compute_metrics(const std::vector<float>& image, const std::vector<float>& reference,
                             const std::vector<float>& reference_variance);

// Mean and half-width of the two-sided 95% confidence interval of the mean (Student t, n - 1 dof).
struct MeanCi {
  double mean = 0, half_width = 0;
};
MeanCi mean_ci95(const std::vector<double>& values);
// Efficiency 1 / (mean(mse) mean(cost)) over trials (not the mean of per-trial reciprocals, which the
// heavy-tailed MSE of a few trials inflates), with the half-width of a 95% interval by the delta method on
// log E = -log mean(mse) - log mean(cost): Var = Var(m)/m^2 + Var(c)/c^2 - 2 Cov(m, c)/(m c) of the means,
// with Student's t for the trial count. Trials are independent (distinct seeds).
MeanCi efficiency_ci95(const std::vector<double>& mse, const std::vector<double>& cost);
double student_t975(int dof);

}  // namespace pathlab::experiments
