#include "rmc/bridge/driver_loader.hpp"

#include <dlfcn.h>

#include <exception>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <utility>

#ifndef RMC_DRIVER_DIR
#define RMC_DRIVER_DIR ""
#endif

namespace rmc::bridge {

namespace {

namespace fs = std::filesystem;

using ApiVersionFunction = int (*)();
using CreateDriverFunction = Driver* (*)();

std::string lastDlError() {
  const char* text = dlerror();
  return text ? text : "(no dlerror text)";
}

bool looksLikePath(const std::string& value) {
  return value.find('/') != std::string::npos ||
         (value.size() >= 3 && value.compare(value.size() - 3, 3, ".so") == 0);
}

// <directory of /proc/self/exe>/../lib, or empty if the link cannot be read.
std::string executableLibraryDirectory() {
  std::error_code error;
  const fs::path executable = fs::read_symlink("/proc/self/exe", error);
  if (error || executable.empty()) return {};
  return (executable.parent_path().parent_path() / "lib").string();
}

std::string joinedList(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

// Opens `path` and creates its driver; throws naming `path` and what went wrong.
LoadedDriver openPlugin(const std::string& path) {
  dlerror();   // clear any stale error
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw std::runtime_error("driver plugin " + path + ": cannot load: " + lastDlError());
  // Closes the library on every error path below.
  struct HandleGuard {
    void* handle;
    ~HandleGuard() {
      if (handle) dlclose(handle);
    }
  } guard{handle};

  auto lookUp = [&](const char* symbol) {
    dlerror();
    void* address = dlsym(handle, symbol);
    if (!address) {
      throw std::runtime_error("driver plugin " + path + ": missing symbol " + symbol + " (" + lastDlError() +
                               "); a plugin exports extern \"C\" rmc_driver_api_version and rmc_create_driver");
    }
    return address;
  };
  const auto api_version = reinterpret_cast<ApiVersionFunction>(lookUp("rmc_driver_api_version"));
  const auto create_driver = reinterpret_cast<CreateDriverFunction>(lookUp("rmc_create_driver"));

  const int version = api_version();
  if (version != kDriverApiVersion) {
    throw std::runtime_error("driver plugin " + path + ": API version mismatch: expected " +
                             std::to_string(kDriverApiVersion) + ", got " + std::to_string(version) +
                             " (rebuild the plugin against this rmc's headers)");
  }
  Driver* driver = nullptr;
  try {
    driver = create_driver();
  } catch (const std::exception& error) {   // a plugin must not throw across the C boundary, but be defensive
    throw std::runtime_error("driver plugin " + path + ": rmc_create_driver threw: " + error.what());
  } catch (...) {
    throw std::runtime_error("driver plugin " + path + ": rmc_create_driver threw");
  }
  if (!driver) throw std::runtime_error("driver plugin " + path + ": rmc_create_driver returned null");
  guard.handle = nullptr;
  return LoadedDriver(handle, driver, path);
}

}  // namespace

LoadedDriver::LoadedDriver(void* library_handle, Driver* driver, std::string path)
    : library_handle_(library_handle), driver_(driver), path_(std::move(path)) {}

LoadedDriver::LoadedDriver(LoadedDriver&& other) noexcept
    : library_handle_(std::exchange(other.library_handle_, nullptr)),
      driver_(std::exchange(other.driver_, nullptr)),
      path_(std::move(other.path_)) {}

LoadedDriver& LoadedDriver::operator=(LoadedDriver&& other) noexcept {
  if (this != &other) {
    release();
    library_handle_ = std::exchange(other.library_handle_, nullptr);
    driver_ = std::exchange(other.driver_, nullptr);
    path_ = std::move(other.path_);
  }
  return *this;
}

LoadedDriver::~LoadedDriver() { release(); }

void LoadedDriver::release() noexcept {
  // The driver's destructor is code of the library: delete it while the library is still mapped.
  delete driver_;
  driver_ = nullptr;
  if (library_handle_) dlclose(library_handle_);
  library_handle_ = nullptr;
}

std::vector<std::string> driverSearchPaths(const std::string& name,
                                           const std::vector<std::string>& search_directories) {
  const std::string file_name = "librmc_driver_" + name + ".so";
  std::vector<std::string> directories = search_directories;
  if (std::string next_to_executable = executableLibraryDirectory(); !next_to_executable.empty()) {
    directories.push_back(std::move(next_to_executable));
  }
  if (std::string built = RMC_DRIVER_DIR; !built.empty()) directories.push_back(std::move(built));
  std::vector<std::string> candidates;
  for (const std::string& directory : directories) {
    std::string candidate = (fs::path(directory.empty() ? "." : directory) / file_name).lexically_normal().string();
    bool duplicate = false;
    for (const std::string& seen : candidates) duplicate = duplicate || seen == candidate;
    if (!duplicate) candidates.push_back(std::move(candidate));
  }
  return candidates;
}

LoadedDriver loadDriver(const std::string& name_or_path, const std::vector<std::string>& search_directories) {
  if (name_or_path.empty()) throw std::runtime_error("driver: empty name (expected e.g. \"sim\" or a .so path)");
  if (looksLikePath(name_or_path)) {
    // dlopen() searches the library path for a name without '/': make "foo.so" mean ./foo.so.
    const std::string path = name_or_path.find('/') == std::string::npos ? "./" + name_or_path : name_or_path;
    std::error_code error;
    if (!fs::exists(path, error)) throw std::runtime_error("driver plugin " + path + ": no such file");
    return openPlugin(path);
  }
  for (const char c : name_or_path) {
    const bool allowed = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                         c == '-';
    if (!allowed) {
      throw std::runtime_error("driver name \"" + name_or_path +
                               "\": expected letters, digits, '_' or '-' (or a path to a .so file)");
    }
  }
  const std::vector<std::string> candidates = driverSearchPaths(name_or_path, search_directories);
  for (const std::string& candidate : candidates) {
    std::error_code error;
    // The first file that exists is the driver: if it fails to load, that error is the one to report.
    if (fs::exists(candidate, error)) return openPlugin(candidate);
  }
  throw std::runtime_error("driver \"" + name_or_path + "\": librmc_driver_" + name_or_path +
                           ".so not found; tried: " + joinedList(candidates) +
                           " (for a plugin elsewhere give its path: --driver /path/to/librmc_driver_NAME.so)");
}

}  // namespace rmc::bridge
