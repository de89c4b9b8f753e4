// Per-sample log lines are rate-limited (rmc::core::RateLimitedLog: the first N of a kind, then one per interval
// with the number suppressed); the cores use the same class.
#pragma once

#include "rmc/core/rate_limited_log.hpp"

namespace rmc::services {

using rmc::core::RateLimitedLog;

}  // namespace rmc::services
