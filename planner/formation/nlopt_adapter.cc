#include "planner/formation/nlopt_adapter.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <stdexcept>
#include <string>

#include "common/check.h"

namespace canopy::planner::formation {
namespace {

constexpr int kMaxRestarts = 4;
constexpr int kMinRestartEvaluations = 10;

double ElapsedS(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct CallbackData {
  const CostCallback* cost = nullptr;
  std::vector<double> best_x;
  double best_cost = std::numeric_limits<double>::infinity();
  int num_evaluations = 0;
  int max_evaluations = 0;
  bool hit_cap = false;
  bool non_finite = false;
  nlopt::opt* opt = nullptr;
};

double Trampoline(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* d = static_cast<CallbackData*>(data);
  if (d->num_evaluations >= d->max_evaluations) {
    // L-BFGS may overrun maxeval inside a line search; the cap is enforced here.
    d->hit_cap = true;
    d->opt->force_stop();
    return std::numeric_limits<double>::max();
  }
  ++d->num_evaluations;
  const double value = (*d->cost)(x, grad.empty() ? nullptr : &grad);
  bool finite = std::isfinite(value);
  for (double g : grad) finite = finite && std::isfinite(g);
  if (!finite) {
    d->non_finite = true;
    d->opt->force_stop();
    return std::numeric_limits<double>::max();
  }
  if (value < d->best_cost) {
    d->best_cost = value;
    d->best_x = x;
  }
  return value;
}

}  // namespace

void LbfgsOptions::Validate() const {
  auto fail = [](const char* field, double value) {
    throw std::invalid_argument(std::string("LbfgsOptions::Validate: ") + field + " = " +
                                std::to_string(value));
  };
  if (max_evaluations <= 0) fail("max_evaluations", max_evaluations);
  if (!(max_time_s > 0.0)) fail("max_time_s", max_time_s);
  if (!(relative_tolerance >= 0.0)) fail("relative_tolerance", relative_tolerance);
  if (vector_storage <= 0) fail("vector_storage", vector_storage);
}

const char* ToString(OptimizerStatus status) {
  switch (status) {
    case OptimizerStatus::kConverged:
      return "converged";
    case OptimizerStatus::kMaxEvaluations:
      return "max_evaluations";
    case OptimizerStatus::kMaxTime:
      return "max_time";
    case OptimizerStatus::kRoundoffLimited:
      return "roundoff_limited";
    case OptimizerStatus::kForcedStop:
      return "forced_stop";
    case OptimizerStatus::kFailure:
      return "failure";
  }
  return "unknown";
}

OptimizerResult MinimizeLbfgs(const CostCallback& cost, std::vector<double>* x,
                              const LbfgsOptions& options) {
  CANOPY_REQUIRE(x != nullptr && !x->empty(), "x is null or empty");
  CANOPY_REQUIRE(static_cast<bool>(cost), "cost is empty");
  options.Validate();
  const auto t0 = std::chrono::steady_clock::now();
  CallbackData data;
  data.cost = &cost;
  data.best_x = *x;
  data.max_evaluations = options.max_evaluations;
  OptimizerResult result;
  // NLopt's L-BFGS gives up (failure / roundoff) when a line search fails, e.g. at a kink of the
  // obstacle term; restarting from the best point with a fresh memory usually goes on.
  for (int run = 0; run < kMaxRestarts; ++run) {
    const int remaining = options.max_evaluations - data.num_evaluations;
    if (run > 0 && remaining < kMinRestartEvaluations) break;
    nlopt::opt opt(nlopt::LD_LBFGS, static_cast<unsigned>(x->size()));
    data.opt = &opt;
    opt.set_min_objective(&Trampoline, &data);
    opt.set_vector_storage(static_cast<unsigned>(options.vector_storage));
    opt.set_maxeval(remaining);
    opt.set_maxtime(options.max_time_s - ElapsedS(t0));
    if (options.max_time_s - ElapsedS(t0) <= 0.0) break;
    opt.set_ftol_rel(options.relative_tolerance);
    std::vector<double> work = data.best_x;
    const double best_before = data.best_cost;
    double final_cost = 0.0;
    try {
      const nlopt::result r = opt.optimize(work, final_cost);
      switch (r) {
        case nlopt::MAXEVAL_REACHED:
          result.status = OptimizerStatus::kMaxEvaluations;
          break;
        case nlopt::MAXTIME_REACHED:
          result.status = OptimizerStatus::kMaxTime;
          break;
        case nlopt::FORCED_STOP:
          result.status = OptimizerStatus::kForcedStop;
          break;
        default:
          result.status = OptimizerStatus::kConverged;
          break;
      }
    } catch (const nlopt::roundoff_limited&) {
      result.status = OptimizerStatus::kRoundoffLimited;
    } catch (const nlopt::forced_stop&) {
      result.status = OptimizerStatus::kForcedStop;
    } catch (const std::runtime_error&) {
      // nlopt::opt throws std::runtime_error for NLOPT_FAILURE.
      result.status = OptimizerStatus::kFailure;
    }
    if (data.hit_cap) {
      result.status = OptimizerStatus::kMaxEvaluations;
      break;
    }
    if (data.non_finite) {
      result.status = OptimizerStatus::kForcedStop;
      break;
    }
    const bool stalled = result.status == OptimizerStatus::kFailure ||
                         result.status == OptimizerStatus::kRoundoffLimited;
    const bool improved = data.best_cost < best_before - 1e-12 * std::abs(best_before);
    if (!stalled || (run > 0 && !improved)) break;
  }
  result.num_evaluations = data.num_evaluations;
  result.cost = data.best_cost;
  *x = data.best_x;
  return result;
}

}  // namespace canopy::planner::formation
