#include "core/output_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "core/atomic_file.h"
#include "core/error.h"

namespace cb {

namespace fs = std::filesystem;

void EnsureWritableDir(const fs::path& dir, const std::string& what) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir.string(), what, "cannot create the output folder: " + ec.message());
  if (!fs::is_directory(dir, ec))
    throw InputError(dir.string(), what, "exists and is not a folder; expected an output folder");
  const fs::path probe = dir / (".cavebench-probe." + std::to_string(::getpid()));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0)
    throw InputError(dir.string(), what, std::string("cannot write into the output folder: ") + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

DirLock::DirLock(const fs::path& dir, const std::string& command) : path_(dir / kFileName) {
  // Open, lock, then check that the path still names the file locked: a holder removes the file
  // when it releases the lock, and a lock taken on a file already unlinked would lock nothing.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0)
      throw InputError(dir.string(), "",
                       std::string("cannot create the lock file ") + path_.string() + ": " + std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      ::close(fd);
      if (err != EWOULDBLOCK)
        throw InputError(dir.string(), "", std::string("cannot lock the folder: ") + std::strerror(err));
      std::string holder;
      try {
        holder = ReadFile(path_);
      } catch (const InputError&) {
      }
      while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
      throw InputError(dir.string(), "",
                       "another cavebench process is writing into this folder (" +
                           (holder.empty() ? std::string("holder unknown") : holder) +
                           "); wait for it to end or use another output folder");
    }
    struct stat open_st, path_st;
    if (::fstat(fd, &open_st) == 0 && ::stat(path_.c_str(), &path_st) == 0 && open_st.st_ino == path_st.st_ino &&
        open_st.st_dev == path_st.st_dev) {
      char host[256] = {0};
      ::gethostname(host, sizeof host - 1);
      const std::string text = "pid " + std::to_string(::getpid()) + ", host " + host + ", command: " + command + "\n";
      if (::ftruncate(fd, 0) == 0) {
        ssize_t n = ::pwrite(fd, text.data(), text.size(), 0);
        (void)n;
      }
      fd_ = fd;
      return;
    }
    ::close(fd);
  }
  throw InputError(dir.string(), "", "cannot lock the folder: its lock file keeps changing");
}

DirLock::~DirLock() {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());
  ::close(fd_);
}

}  // namespace cb
