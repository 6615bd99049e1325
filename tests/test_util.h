// Shared helpers of the test suite: analytic scenes built in code, statistics, running the binary.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "algorithm.h"
#include "film.h"
#include "render.h"
#include "scene.h"

namespace pathlab::test {

inline const std::string kSourceDir = PATHLAB_SOURCE_DIR;
inline const std::string kBinary = PATHLAB_BINARY;
// Whether the libraries under test are built with the sanitizers (about 10 times slower): the largest renders
// of a test then shrink (fewer pixels or samples, the same statistics at lower power), never their tolerances.
#ifdef PATHLAB_SANITIZED
inline constexpr bool kSanitized = PATHLAB_SANITIZED;
#else
inline constexpr bool kSanitized = false;
#endif

// The registry is the only list of algorithms: algorithm-generic tests iterate over these.
std::vector<std::string> algorithms();           // every registered algorithm
std::vector<std::string> unbiased_algorithms();  // those whose AlgorithmTraits say unbiased
// An algorithm's parameters for a test: none, or for a biased algorithm (AlgorithmTraits::unbiased false) the
// depth cap it requires.
json test_params(const std::string& algorithm, int max_depth);
// An algorithm or scene name as a GoogleTest parameter name ("v1.0m" -> "v1_0m").
std::string gtest_name(std::string name);

// The white furnace: a closed cube of albedo a whose inner faces all emit Le, camera inside at its centre.
// Every pixel's exact value is Le / (1 - a) (Le (1 - a^(N+1)) / (1 - a) truncated after N bounces).
SceneDesc furnace_desc(float albedo, float Le, int resolution = 8);

// Renders and returns the film and stats.
struct RenderResult {
  Film film;
  RenderStats stats;
};
RenderResult render_scene(const Scene& scene, const std::string& algorithm, const json& params, std::uint32_t spp,
                          std::uint64_t seed = 1, int threads = 0, const std::string& sampler = "independent",
                          bool point_filter = false);

// Mean over pixels and channels of the film, and its standard error from the per-pixel variances.
struct MeanEstimate {
  double mean, standard_error;
};
MeanEstimate image_mean(const Film& film);

// An empty scratch folder under the system's temporary folder, pathlab_<name>, emptied first.
std::filesystem::path scratch_dir(const std::string& name);

// The bytes of a file ("" when unreadable).
std::string read_file_bytes(const std::string& path);

// Runs a shell command; returns the exit status and captures stderr+stdout.
int run_command(const std::string& command, std::string* output = nullptr);

// Chi-square goodness of fit of a direction sampler against its density (Mitsuba's ChiSquare test, in
// a polar grid around `axis`): bins equal in solid angle for theta in [0, theta_max] and uniform in phi;
// one more bin for directions beyond theta_max and for failed samples (nullopt); expected counts by
// Gauss-Legendre quadrature of the pdf per bin; bins expecting fewer than 5 are pooled.
struct ChiSquareResult {
  double chi2;
  int dof;
  double p_value;
};
ChiSquareResult chi_square_directions(const std::function<std::optional<Vec3>()>& sample,
                                      const std::function<double(const Vec3&)>& pdf, const Vec3& axis, double theta_max,
                                      int samples, int n_theta = 16, int n_phi = 24);
// Chi-square of observed counts against expected counts (pooling bins expecting fewer than 5).
ChiSquareResult chi_square(const std::vector<double>& observed, const std::vector<double>& expected);

// Loads every file listed in `expected_file` (file name -> expected message fragment) from `dir` with
// `load` and checks that each raises one line starting with the file's path and containing the fragment.
// Returns the number of files checked.
std::size_t expect_corpus_rejected(const std::string& dir, const std::string& expected_file,
                                   const std::function<void(const std::string&)>& load);

// Per-pixel z-test of a film against a reference (the method of Mitsuba's render regression tests): a
// pixel fails when any channel's two-sided p-value is below alpha; where both variances are 0 (a directly
// seen light) the means must agree to 1e-6. Returns the failing pixels and a line for each.
struct PixelZTest {
  int failed = 0;
  std::string report;
};
// `include`, when given, picks the pixels tested.
PixelZTest pixel_z_test(const Film& film, const Film& reference, double alpha,
                        const std::function<bool(std::size_t)>& include = {});

// Sidak-corrected per-test significance for `tests` tests at family level alpha.
double sidak(double alpha, double tests);
// Upper tail probability of the chi-square distribution with k degrees of freedom.
double chi2_sf(double x, double k);
// Two-sided normal tail: P(|Z| > z).
double normal_two_sided(double z);
// Two-sided tail of Student's t distribution: P(|T| > t) with `dof` degrees of freedom.
double student_two_sided(double t, double dof);

}  // namespace pathlab::test
