// Loads a driver plugin (driver.hpp): a shared library exporting rmc_driver_api_version() and
// rmc_create_driver(). The LoadedDriver owns both the library handle and the driver it created.
#pragma once

#include <string>
#include <vector>

#include "rmc/bridge/driver.hpp"

namespace rmc::bridge {

class LoadedDriver {
 public:
  LoadedDriver() = default;
  LoadedDriver(void* library_handle, Driver* driver, std::string path);
  LoadedDriver(LoadedDriver&& other) noexcept;
  LoadedDriver& operator=(LoadedDriver&& other) noexcept;
  LoadedDriver(const LoadedDriver&) = delete;
  LoadedDriver& operator=(const LoadedDriver&) = delete;
  // Deletes the driver, then closes the library (the driver's code lives in it). It does not call
  // deactivate(): the bridge does that, and checks its status.
  ~LoadedDriver();

  explicit operator bool() const { return driver_ != nullptr; }
  Driver& operator*() const { return *driver_; }
  Driver* operator->() const { return driver_; }
  Driver* get() const { return driver_; }
  const std::string& path() const { return path_; }   // the file that was loaded

 private:
  void release() noexcept;

  void* library_handle_ = nullptr;
  Driver* driver_ = nullptr;
  std::string path_;
};

// `name_or_path`: a value containing '/' or ending in ".so" is a file; otherwise librmc_driver_<name>.so is looked
// for in `search_directories` (in order), then in <directory of the running executable>/../lib (build/lib for
// build/bin/rmc-bridge, <prefix>/lib when installed; no build path is compiled in). Throws std::runtime_error
// naming the file(s) tried, with dlerror()'s text, the missing symbol or the API version mismatch.
LoadedDriver loadDriver(const std::string& name_or_path, const std::vector<std::string>& search_directories = {});

// The candidate files loadDriver() tries for a driver name, in order (for messages and --help).
std::vector<std::string> driverSearchPaths(const std::string& name, const std::vector<std::string>& search_directories);

}  // namespace rmc::bridge
