#include "metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "csv.h"
#include "summary.h"

namespace pathlab::experiments {

TEST(Metrics, HandComputedValues) {
  // One pixel, x = (1, 2, 3), r = (1, 1, 1): errors 0, 1, 2.
  const ErrorMetrics m = compute_metrics({1, 2, 3}, {1, 1, 1}, {0.1f, 0.1f, 0.1f});
  EXPECT_DOUBLE_EQ(m.mse, 5.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.rmse, std::sqrt(5.0 / 3.0));
  EXPECT_NEAR(m.relmse, (1.0 + 4.0) / (1.01 * 1.01) / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.mae, 1.0);
  EXPECT_DOUBLE_EQ(m.bias, 1.0);
  EXPECT_NEAR(m.mse_corrected, 5.0 / 3.0 - 0.1, 1e-7);
  // Two pixels with signed errors that cancel: bias 0, MAE and MSE do not.
  const ErrorMetrics c = compute_metrics({0, 0, 0, 2, 2, 2}, {1, 1, 1, 1, 1, 1}, {});
  EXPECT_DOUBLE_EQ(c.bias, 0.0);
  EXPECT_DOUBLE_EQ(c.mae, 1.0);
  EXPECT_DOUBLE_EQ(c.mse, 1.0);
  EXPECT_DOUBLE_EQ(c.mse_corrected, 1.0);
  EXPECT_THROW(compute_metrics({1}, {1, 2}, {}), std::invalid_argument);
}

TEST(Metrics, ConfidenceIntervalUsesStudentT) {
  const MeanCi ci = mean_ci95({1.0, 2.0, 3.0});
  EXPECT_DOUBLE_EQ(ci.mean, 2.0);
  EXPECT_NEAR(ci.half_width, 4.303 / std::sqrt(3.0), 1e-9);  // sd = 1, t(0.975, 2) = 4.303
  EXPECT_EQ(mean_ci95({5.0}).half_width, 0.0);
  EXPECT_NEAR(student_t975(1000), 1.96, 1e-12);
}

TEST(Summary, MeansAndCostsFromATinyTable) {
  Table runs;
  runs.columns = {"scene",
                  "algorithm",
                  "label",
                  "sampler",
                  "mode",
                  "budget_s",
                  "spp",
                  "width",
                  "height",
                  "mse",
                  "rmse",
                  "relmse",
                  "mae",
                  "bias",
                  "mse_corrected",
                  "wall_s",
                  "rays_pp",
                  "efficiency_time",
                  "efficiency_rays",
                  "samples",
                  "camera_rays_pp",
                  "shadow_rays_pp",
                  "indirect_rays_pp",
                  "rays_per_bounce",
                  "shadow_rays_per_bounce",
                  "mean_path_length"};
  for (int t = 0; t < 2; ++t)
    runs.add({{"scene", "s"},
              {"algorithm", "v1.1"},
              {"label", "v1.1"},
              {"sampler", "independent"},
              {"mode", "equal-spp"},
              {"budget_s", "0"},
              {"spp", "4"},
              {"width", "2"},
              {"height", "2"},
              {"mse", t ? "3" : "1"},
              {"rmse", "1"},
              {"relmse", "1"},
              {"mae", "1"},
              {"bias", "0"},
              {"mse_corrected", "1"},
              {"wall_s", "0.5"},
              {"rays_pp", "16"},
              {"efficiency_time", "1"},
              {"efficiency_rays", "1"},
              {"samples", "16"},
              {"camera_rays_pp", "4"},
              {"shadow_rays_pp", "4"},
              {"indirect_rays_pp", "8"},
              {"rays_per_bounce", "2"},
              {"shadow_rays_per_bounce", "0.5"},
              {"mean_path_length", "3"}});
  const Table s = summarise_runs(runs);
  ASSERT_EQ(s.rows.size(), 1u);
  EXPECT_EQ(s.rows[0][s.column("trials")], "2");
  EXPECT_EQ(s.rows[0][s.column("mse_mean")], "2");
  EXPECT_EQ(s.rows[0][s.column("mse_ci95")], fmt(12.706 * 1.0));  // sd sqrt(2), n = 2
  // Efficiency from the means: 1 / (mean mse 2 x wall 0.5) = 1, where the mean of the per-trial
  // reciprocals 1 / (1 x 0.5) and 1 / (3 x 0.5) would be 4/3. Its delta-method half-width: Var(mean mse)
  // = 2 / 2 = 1, over mean^2 = 4 gives var(log E) = 1/4 (the time is constant), so 12.706 x 1 x 0.5.
  EXPECT_EQ(s.rows[0][s.column("efficiency_time_mean")], "1");
  EXPECT_EQ(s.rows[0][s.column("efficiency_time_ci95")], fmt(12.706 * 0.5));
  EXPECT_EQ(s.rows[0][s.column("efficiency_rays_mean")], fmt(1.0 / (2.0 * 16.0)));
  const Table c = cost_table(runs);
  ASSERT_EQ(c.rows.size(), 1u);
  EXPECT_EQ(c.rows[0][c.column("rays_per_sample")], "4");  // 16 rays per pixel at 4 spp
  EXPECT_EQ(c.rows[0][c.column("shadow_rays_per_sample")], "1");
  EXPECT_EQ(c.rows[0][c.column("shadow_rays_per_bounce")], "0.5");
  EXPECT_EQ(c.rows[0][c.column("mrays_per_s")], fmt(2 * 64 / 1.0 * 1e-6));
}

}  // namespace pathlab::experiments
