// GMM fit on forest camera frames: ours (planner::mapping::FitGmm) vs OpenCV's cv::ml::EM with
// the same K, full covariances and the same stopping rule. Counters: ms per frame, and "ll",
// the mean log-likelihood per point of the fitted model (same evaluation code for both).

#include <benchmark/benchmark.h>

#include <chrono>
#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>
#include <vector>

#include "planner/mapping/gmm.h"
#include "planner/mapping/voxel_downsample.h"
#include "test_support/forest_frames.h"

namespace canopy::planner::mapping {
namespace {

/// Frames of the default camera on a straight forest flight (as in the tests), downsampled at
/// 0.05 m (about 2,100 points each), the frames of every figure in docs/benchmarks.md; the
/// default voxel (MapBuilderParams, 0.1 m) leaves about 620, a third of the fit's work.
const std::vector<std::vector<Eigen::Vector3d>>& Frames() {
  static const std::vector<std::vector<Eigen::Vector3d>> frames = [] {
    constexpr double kVoxel = 0.05;
    const testing::ForestFlight flight = testing::MakeForestFlight(1, 26);
    std::vector<std::vector<Eigen::Vector3d>> out;
    for (const auto& f : flight.frames) out.push_back(VoxelDownsample(f.points_W, kVoxel));
    return out;
  }();
  return frames;
}

double MeanPoints() {
  double n = 0.0;
  for (const auto& f : Frames()) n += static_cast<double>(f.size());
  return n / static_cast<double>(Frames().size());
}

Gmm FitOpenCv(const std::vector<Eigen::Vector3d>& points, const EmParams& params) {
  cv::Mat samples(static_cast<int>(points.size()), 3, CV_64F);
  for (int i = 0; i < samples.rows; ++i) {
    for (int a = 0; a < 3; ++a) samples.at<double>(i, a) = points[i][a];
  }
  cv::Ptr<cv::ml::EM> em = cv::ml::EM::create();
  em->setClustersNumber(NumComponents(samples.rows, params));
  em->setCovarianceMatrixType(cv::ml::EM::COV_MAT_GENERIC);
  em->setTermCriteria(cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS,
                                       params.max_iterations, params.relative_tolerance));
  em->trainEM(samples);
  const cv::Mat means = em->getMeans();
  const cv::Mat weights = em->getWeights();
  std::vector<cv::Mat> covs;
  em->getCovs(covs);
  Gmm gmm;
  for (int k = 0; k < means.rows; ++k) {
    Gaussian3 g;
    g.weight = weights.at<double>(0, k);
    for (int a = 0; a < 3; ++a) g.mean[a] = means.at<double>(k, a);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) g.covariance(a, b) = covs[k].at<double>(a, b);
    gmm.components.push_back(g);
  }
  return gmm;
}

double SafeMeanLogLikelihood(Gmm gmm, const std::vector<Eigen::Vector3d>& points) {
  try {
    return gmm.MeanLogLikelihood(points);
  } catch (const std::invalid_argument&) {
    // A singular covariance (planar cluster): evaluate with our ridge.
    for (auto& g : gmm.components) g.covariance.diagonal().array() += EmParams{}.covariance_ridge;
    return gmm.MeanLogLikelihood(points);
  }
}

void BM_GmmFit_Canopy(benchmark::State& state) {
  const auto& frames = Frames();
  const EmParams params;
  double ll = 0.0;
  double iterations = 0.0;
  double components = 0.0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    Rng rng(i);
    const EmResult r = FitGmm(frames[i], params, &rng);
    ll += r.gmm.MeanLogLikelihood(frames[i]);
    iterations += r.iterations;
    components += static_cast<double>(r.gmm.components.size());
  }
  std::size_t i = 0;
  double total_ms = 0.0;
  for (auto _ : state) {
    Rng rng(i % frames.size());
    const auto t0 = std::chrono::steady_clock::now();
    EmResult r = FitGmm(frames[i % frames.size()], params, &rng);
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(r);
    ++i;
  }
  const double n = static_cast<double>(frames.size());
  state.counters["ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["ll"] = ll / n;
  state.counters["iters"] = iterations / n;
  state.counters["K"] = components / n;
  state.counters["points"] = MeanPoints();
}
BENCHMARK(BM_GmmFit_Canopy)->Unit(benchmark::kMillisecond);

void BM_GmmFit_OpenCvEm(benchmark::State& state) {
  const auto& frames = Frames();
  const EmParams params;
  cv::setNumThreads(1);
  // Fitting all frames once is slow (~0.5 s each): do it once per process, not per repetition.
  static const double ll = [&] {
    double sum = 0.0;
    for (const auto& f : frames) sum += SafeMeanLogLikelihood(FitOpenCv(f, params), f);
    return sum;
  }();
  std::size_t i = 0;
  double total_ms = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    Gmm g = FitOpenCv(frames[i % frames.size()], params);
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(g);
    ++i;
  }
  state.counters["ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["ll"] = ll / static_cast<double>(frames.size());
  state.counters["points"] = MeanPoints();
}
BENCHMARK(BM_GmmFit_OpenCvEm)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace canopy::planner::mapping
