#include "core/log.h"

#include <mutex>

namespace cb {

LogLevel& GlobalLogLevel() {
  static LogLevel level = LogLevel::kInfo;
  return level;
}

void LogLine(LogLevel level, const std::string& message) {
  static std::mutex mutex;
  static const char* const kNames[] = {"debug", "info", "warning", "error", ""};
  std::lock_guard<std::mutex> lock(mutex);
  std::cerr << "[cavebench " << kNames[static_cast<int>(level)] << "] " << message << "\n";
}

}  // namespace cb
