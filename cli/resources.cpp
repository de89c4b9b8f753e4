#include "resources.hpp"

#include <system_error>

namespace rmc::cli {

std::filesystem::path executableDirectory() {
  std::error_code error;
  auto self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::current_path() : self.parent_path();
}

std::filesystem::path dataDirectory() {
  return (executableDirectory() / ".." / "share" / "rmc").lexically_normal();
}

std::filesystem::path dataFile(const std::string& relative) {
  return (dataDirectory() / relative).lexically_normal();
}

}  // namespace rmc::cli
