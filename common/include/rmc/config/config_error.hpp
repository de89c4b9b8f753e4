// The error of a configuration loader (robot file, scenario): every problem of the file at once.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace rmc::config {

// Every problem of one file, one per line (what() joins them).
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(std::vector<std::string> errors);
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::vector<std::string> errors_;
};

}  // namespace rmc::config
