// One benchmark configuration (controller, n, k) behind a small virtual
// interface, so that main.cpp sees every (n, k) the same way while each
// chain_case.cpp translation unit instantiates the controllers of one n.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "counting_scalar.hpp"

namespace bench {

enum class Kind { osftde, osf, pseudo_inverse };

inline const char* to_string(Kind k) {
  switch (k) {
    case Kind::osftde: return "osftde";
    case Kind::osf: return "osf";
    case Kind::pseudo_inverse: return "pseudo_inverse";
  }
  return "?";
}

struct CaseInfo {
  Kind kind = Kind::osftde;
  int n = 0;                   // degrees of freedom
  int k = 0;                   // number of tasks
  std::vector<int> task_dims;  // m_1 .. m_k, in priority order
  std::string label() const {
    return std::string(to_string(kind)) + ":" + std::to_string(n) + ":" + std::to_string(k);
  }
};

// Operation counts of one step(), over a run of steps of the counting-scalar twin.
struct OpStats {
  std::size_t steps = 0;
  OpCounts total;                 // summed over the steps
  std::uint64_t flops_min = 0;    // per step
  std::uint64_t flops_max = 0;    // per step (differs from min when a data-dependent
                                  // path, e.g. an eigen-decomposition, iterates)
  std::size_t singular_steps = 0; // steps whose status was singular_task
  double max_torque_difference = 0;  // max |tau_counted - tau_double| / max(1, |tau_double|) (sanity)
  double flops_mean() const { return steps ? double(total.flops()) / double(steps) : 0.0; }
  double per_step(std::uint64_t c) const { return steps ? double(c) / double(steps) : 0.0; }
};

class Case {
 public:
  virtual ~Case() = default;
  virtual const CaseInfo& info() const = 0;
  // steps on the measurement table, no timing (warm-up, callgrind).
  virtual void run_untimed(std::size_t steps) = 0;
  // steps, each timed on its own; ns[i] = duration of step i. No allocation.
  virtual void run_timed(std::int64_t* ns, std::size_t steps) = 0;
  // A fresh controller on the counting scalar (and a fresh double twin, as a
  // cross-check) over `steps` table entries after `warmup` steps.
  virtual OpStats count_ops(std::size_t warmup, std::size_t steps) = 0;
  // Largest |torque| commanded in run_timed so far (the input is open loop:
  // OSFTDE's delayed force integrates the mismatch, so this shows whether the
  // clamp at 1e9 ever engaged).
  virtual double max_abs_torque() const = 0;
};

using CaseList = std::vector<std::unique_ptr<Case>>;

// Appends the 9 cases (3 controllers x k = 1..3) of the N-link chain.
// Defined in chain_case.hpp, instantiated once per N in chain_n<N>.cpp.
template <int N>
void add_chain_cases(CaseList& out);

// Sink the benchmark writes every torque into, so no step can be optimised away.
extern volatile double g_sink;

}  // namespace bench
