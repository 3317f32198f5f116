// Output folders a command writes into (a run directory, a sweep directory): made and checked
// before the work starts, and locked against a second cavebench process writing into the same
// folder at the same time.
//
// The lock is advisory (flock(2) on DIR/.cavebench.lock): it keeps cavebench processes apart, not
// other programs. The lock file holds the holder's pid, host and command line, so that the
// refusal can say who holds it; it is removed when the lock is released. On file systems where
// flock is not supported (some NFS set-ups) locking is refused with the reason.
#pragma once

#include <filesystem>
#include <string>

namespace cb {

/// Creates `dir` (and its parents) and checks that a file can be created in it, with a probe file
/// that is removed again. InputError naming the path and the reason (not a directory, read-only,
/// permission, name too long, a symlink loop) otherwise. `what` names the option ("--out").
void EnsureWritableDir(const std::filesystem::path& dir, const std::string& what);

/// Holds the advisory lock on a folder for its lifetime.
class DirLock {
 public:
  /// Takes the lock on `dir` (which must exist) or throws InputError naming the folder and the
  /// holder (pid, host, command) when another process holds it. `command` is recorded.
  DirLock(const std::filesystem::path& dir, const std::string& command);
  ~DirLock();
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

  static constexpr const char* kFileName = ".cavebench.lock";

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

}  // namespace cb
