#include "rmc/sim/run_record_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "rmc/safety/safety_supervisor.hpp"

namespace rmc::sim {

namespace {

// Sizes of the optional estimate columns, taken from the first row (the estimate is sized once in
// initialize()).
struct EstimateColumns {
  Eigen::Index phi_hat = 0, delta_hat = 0, d_hat = 0;
};

EstimateColumns estimateColumns(const RunRecord& record) {
  EstimateColumns c;
  if (record.size() == 0) return c;
  if (!record.phi_hat.empty()) c.phi_hat = record.phi_hat.front().size();
  if (!record.delta_hat.empty()) c.delta_hat = record.delta_hat.front().size();
  if (!record.d_hat.empty()) c.d_hat = record.d_hat.front().size();
  return c;
}

void appendNumber(std::string& line, double value) {
  if (std::isnan(value)) {
    line += "nan";
    return;
  }
  // Shortest text that reads back to the same double (full round-trip precision, like "%.17g" but shorter).
  char buffer[32];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  line.append(buffer, result.ptr);
}

void appendVector(std::string& line,
                  const std::vector<Eigen::VectorXd>& rows,
                  std::size_t k,
                  Eigen::Index size) {
  for (Eigen::Index i = 0; i < size; ++i) {
    line += ',';
    // A row whose estimate changed size (not expected) is padded with nan rather than misaligning columns.
    const bool present = k < rows.size() && i < rows[k].size();
    appendNumber(line, present ? rows[k][i] : std::nan(""));
  }
}

}  // namespace

std::vector<std::string> runRecordCsvHeader(const RunRecord& record) {
  std::vector<std::string> header{"t"};
  for (const char* name : {"q", "qd", "q_d", "qd_d", "qdd_d", "tau"}) {
    for (int i = 0; i < record.dof; ++i) header.push_back(std::string(name) + "." + std::to_string(i));
  }
  header.push_back("V");
  const EstimateColumns c = estimateColumns(record);
  for (Eigen::Index i = 0; i < c.phi_hat; ++i) header.push_back("phi_hat." + std::to_string(i));
  for (Eigen::Index i = 0; i < c.delta_hat; ++i) header.push_back("delta_hat." + std::to_string(i));
  header.push_back("epsilon");
  for (Eigen::Index i = 0; i < c.d_hat; ++i) header.push_back("d_hat." + std::to_string(i));
  header.push_back("saturated");
  header.push_back("safety_state");
  header.push_back("safety_reason");
  for (int i = 0; i < record.dof; ++i) header.push_back("tau_ext." + std::to_string(i));
  return header;
}

void writeRunRecordCsv(std::ostream& out, const RunRecord& record) {
  const std::vector<std::string> header = runRecordCsvHeader(record);
  std::string line;
  for (std::size_t c = 0; c < header.size(); ++c) line += (c ? "," : "") + header[c];
  out << line << '\n';
  const EstimateColumns c = estimateColumns(record);
  const Eigen::Index n = record.dof;
  for (std::size_t k = 0; k < record.size(); ++k) {
    line.clear();
    appendNumber(line, record.t[k]);
    for (const std::vector<Eigen::VectorXd>* rows :
         {&record.q, &record.qd, &record.q_d, &record.qd_d, &record.qdd_d, &record.tau}) {
      appendVector(line, *rows, k, n);
    }
    line += ',';
    appendNumber(line, k < record.lyapunov.size() ? record.lyapunov[k] : std::nan(""));
    appendVector(line, record.phi_hat, k, c.phi_hat);
    appendVector(line, record.delta_hat, k, c.delta_hat);
    line += ',';
    appendNumber(line, k < record.epsilon.size() ? record.epsilon[k] : std::nan(""));
    appendVector(line, record.d_hat, k, c.d_hat);
    line += ',';
    line += (k < record.saturated.size() && record.saturated[k]) ? '1' : '0';
    // Safety columns; an unsupervised record has none of them (UNKNOWN, nan).
    line += ',';
    line += k < record.safety_state.size() ? rmc::safety::stateName(record.safety_state[k]) : "UNKNOWN";
    line += ',';
    line += k < record.safety_reason.size() ? rmc::safety::reasonName(record.safety_reason[k]) : "UNKNOWN";
    appendVector(line, record.tau_ext, k, n);
    out << line << '\n';
  }
}

void writeRunRecordCsvFile(const std::string& path, const RunRecord& record) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot open '" + path + "' for writing");
  writeRunRecordCsv(out, record);
  out.flush();
  if (!out) throw std::runtime_error("error writing '" + path + "'");
}

RunSummary summarizeRunRecord(const RunRecord& record) {
  RunSummary s;
  s.steps = record.size();
  double sum_squares = 0.0;
  for (std::size_t k = 0; k < record.size(); ++k) {
    double error = (record.q_d[k] - record.q[k]).norm();
    if (std::isnan(error))
      error = std::numeric_limits<double>::infinity();  // a diverged run must show as such
    s.max_error = std::max(s.max_error, error);
    sum_squares += error * error;
    s.final_error = error;
    if (record.saturated[k]) ++s.saturated_steps;
    if (record.tau[k].size()) s.max_abs_tau = std::max(s.max_abs_tau, record.tau[k].cwiseAbs().maxCoeff());
  }
  if (s.steps) s.rms_error = std::sqrt(sum_squares / static_cast<double>(s.steps));
  return s;
}

}  // namespace rmc::sim
