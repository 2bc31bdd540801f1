#pragma once

#include <functional>
#include <vector>

namespace canopy::planner::formation {

/// Options of the L-BFGS run (NLopt LD_LBFGS).
struct LbfgsOptions {
  int max_evaluations = 300;         ///< Cap on cost evaluations, > 0.
  double max_time_s = 10.0;          ///< Wall-clock cap, s, > 0: a backstop, far above what
                                     ///< max_evaluations takes, since hitting it makes the result
                                     ///< depend on the machine's speed (not bit-reproducible).
  double relative_tolerance = 1e-5;  ///< Stop on this relative change of the cost, >= 0.
  int vector_storage = 8;            ///< L-BFGS memory (set_vector_storage), > 0.
  void Validate() const;             ///< Throws std::invalid_argument naming the bad field.
};

enum class OptimizerStatus {
  kConverged,        ///< A tolerance was met.
  kMaxEvaluations,   ///< Stopped by max_evaluations.
  kMaxTime,          ///< Stopped by max_time_s.
  kRoundoffLimited,  ///< NLopt's roundoff_limited: no further progress possible.
  kForcedStop,       ///< The cost returned a non-finite value (or threw); stopped.
  kFailure,          ///< NLopt reported a generic failure.
};

/// Name of a status ("converged", ...).
const char* ToString(OptimizerStatus status);

struct OptimizerResult {
  OptimizerStatus status = OptimizerStatus::kFailure;
  double cost = 0.0;        ///< Best cost seen (the returned x's), finite unless nothing was.
  int num_evaluations = 0;  ///< Cost evaluations performed.
};

/// Cost callback: value at x, and the gradient into *gradient (same size) when it is not null.
using CostCallback = std::function<double(const std::vector<double>& x, std::vector<double>*)>;

/// Minimises `cost` from *x with NLopt's LD_LBFGS; *x gets the best point seen. When L-BFGS
/// stops on a failed line search (failure / roundoff) it is restarted from the best point, up to
/// 3 times while it still improves and evaluations remain; caps apply to all runs together. The
/// only place in Canopy that includes nlopt.hpp; NLopt's exceptions are mapped to OptimizerStatus.
/// Throws std::invalid_argument on an empty x or bad options.
OptimizerResult MinimizeLbfgs(const CostCallback& cost, std::vector<double>* x,
                              const LbfgsOptions& options);

}  // namespace canopy::planner::formation
