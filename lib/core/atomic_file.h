// Crash-safe output: every result file is written to a temporary
// beside its destination and renamed over it, so a reader sees either the old file or the whole new
// one, never half of one. summary.json, whose presence marks a finished sweep cell, relies on it.
#pragma once

#include <filesystem>
#include <string>

namespace cb {

/// Writes `content` to `path` atomically (temporary in the same directory, fsync, rename).
/// Throws InputError naming the path when the directory cannot be written.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& content);

/// Reads a whole file; throws InputError naming it when missing.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace cb
