// Where `rmc` finds its files (the plotting script, the robots of config/): relative to the running executable,
// never a path compiled in. The executable is <prefix>/bin/rmc in an installed tree (`cmake --install`) and
// <build>/bin/rmc in a build tree; both have the files in ../share/rmc/ (in a build tree: symbolic links to the
// source's config/, scripts/ and deploy/, made when CMake configures; README "Install").
#pragma once

#include <filesystem>
#include <string>

namespace rmc::cli {

// The directory of /proc/self/exe (the current directory if the link cannot be read): where the services are.
std::filesystem::path executableDirectory();

// <executableDirectory()>/../share/rmc, lexically normal.
std::filesystem::path dataDirectory();

// dataDirectory() / relative, whether it exists or not (callers check and name it in their message).
std::filesystem::path dataFile(const std::string& relative);

}  // namespace rmc::cli
