// Minimal leveled logging to stderr. Library code logs sparingly (warnings, fallbacks); per-step
// diagnostics go to the run's files, not here.
#pragma once

#include <iostream>
#include <sstream>
#include <string>

namespace cb {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3, kQuiet = 4 };

LogLevel& GlobalLogLevel();

void LogLine(LogLevel level, const std::string& message);

#define CB_LOG(level, expr)                                                    \
  do {                                                                         \
    if (static_cast<int>(level) >= static_cast<int>(::cb::GlobalLogLevel())) { \
      std::ostringstream cb_log_os_;                                           \
      cb_log_os_ << expr;                                                      \
      ::cb::LogLine(level, cb_log_os_.str());                                  \
    }                                                                          \
  } while (0)

#define CB_INFO(expr) CB_LOG(::cb::LogLevel::kInfo, expr)
#define CB_WARN(expr) CB_LOG(::cb::LogLevel::kWarn, expr)
#define CB_DEBUG(expr) CB_LOG(::cb::LogLevel::kDebug, expr)

}  // namespace cb
