// The run record of `rmc sim` as CSV, one row per control step, and the summary printed after a run.
//
// Columns, in this order (i = joint 0..n-1):
//   t, q.i, qd.i, q_d.i, qd_d.i, qdd_d.i, tau.i  always (tau = torque applied over [t_k, t_k+1))
//   V                          always (the scheme's Lyapunov function; nan where none)
//   phi_hat.k, delta_hat.k     only when the scheme's estimate has them (sizes from the first row's Estimate:
//                              10 n and 3 for the chapter's schemes)
//   epsilon                    always (nan unless the estimate has delta_hat)
//   d_hat.i                    only when the estimate has a disturbance estimate (n)
//   saturated                  always (0/1: law saturation, supervisor or plant effort clamp)
//   safety_state               always: the supervisor's state after step k (INIT, HOLD, ACTIVE, STOPPING,
//                              FAULT)
//   safety_reason              always: why it is not ACTIVE (NONE, COLLISION, POSITION_LIMIT, ...:
//                              rmc::safety::reasonName); both UNKNOWN in a record without them
//   tau_ext.i                  always: the momentum observer's estimate of the external torques [N m]
// Numbers are written at full round-trip precision (std::to_chars: the shortest text that reads back to the
// same double, bit-exactly); NaN is written as "nan", infinities as "inf" / "-inf".
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "rmc/sim/closed_loop.hpp"

namespace rmc::sim {

std::vector<std::string> runRecordCsvHeader(const RunRecord& record);
void writeRunRecordCsv(std::ostream& out, const RunRecord& record);
// Throws std::runtime_error when the file cannot be written.
void writeRunRecordCsvFile(const std::string& path, const RunRecord& record);

// Tracking error e_k = q_d,k - q_k over the run (Euclidean norm over the joints, rad).
struct RunSummary {
  std::size_t steps = 0;
  double final_error = 0.0;  // |e| at the last step
  double max_error = 0.0;    // max_k |e_k|
  double rms_error = 0.0;    // sqrt(mean_k |e_k|^2)
  std::size_t saturated_steps = 0;
  double max_abs_tau = 0.0;  // [N m]
};
RunSummary summarizeRunRecord(const RunRecord& record);

}  // namespace rmc::sim
