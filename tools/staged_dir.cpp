#include "tools/staged_dir.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "tools/cli.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

std::string reason(int err) { return std::strerror(err); }

/// Opens a folder for locking; -1 with errno when it cannot.
int openDir(const fs::path& p) { return ::open(p.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); }

bool sameInode(int fd, const fs::path& p) {
  struct stat a {}, b {};
  return ::fstat(fd, &a) == 0 && ::lstat(p.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

}  // namespace

bool pathTaken(const fs::path& p) {
  std::error_code ec;
  return fs::exists(fs::symlink_status(p, ec));
}

fs::path outputFolder(const std::string& option, const std::string& text) {
  if (text.empty()) throw UsageError(option + " expects a folder path, got an empty string");
  std::string s = text;
  while (s.size() > 1 && s.back() == '/') s.pop_back();
  const fs::path p(s);
  const std::string leaf = p.filename().string();
  if (s == "/" || leaf == "." || leaf == "..")
    throw UsageError(option + " expects a new folder's path, got '" + text + "'");
  return p;
}

StagedDir::StagedDir(fs::path f, const std::string& suffix) : final_dir(std::move(f)) {
  staging = final_dir.string() + suffix;
  if (pathTaken(final_dir))
    throw OutputTaken("output folder '" + final_dir.string() + "' already exists; remove it or choose another", false);
  std::error_code ec;
  const fs::path parent = final_dir.parent_path();
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec && !fs::is_directory(parent))
      throw std::runtime_error("cannot create the folder '" + parent.string() + "': " + ec.message());
  }
  // The staging folder appears under its name already locked: built under a name no one else
  // uses, locked, then renamed into place (rename of a folder fails when the target exists).
  const fs::path tmp = staging.string() + ".new-" + std::to_string(::getpid());
  fs::remove_all(tmp, ec);
  if (::mkdir(tmp.c_str(), 0777) != 0)
    throw std::runtime_error("cannot create the folder '" + tmp.string() + "': " + reason(errno));
  lock_fd_ = openDir(tmp);
  if (lock_fd_ < 0 || ::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    fs::remove_all(tmp, ec);
    throw std::runtime_error("cannot lock the folder '" + tmp.string() + "': " + reason(err));
  }
  for (int attempt = 0;; ++attempt) {
    if (::rename(tmp.c_str(), staging.c_str()) == 0) break;
    const int err = errno;
    if ((err != EEXIST && err != ENOTEMPTY && err != ENOTDIR && err != EISDIR) || attempt > 100) {
      fs::remove_all(tmp, ec);
      throw std::runtime_error("cannot create the folder '" + staging.string() + "': " + reason(err));
    }
    // Something is at the staging name. A live owner holds its lock: leave it. Otherwise its
    // owner died; it is moved aside (only a holder of its lock moves it, and we check that the
    // name still means the folder we locked) and removed.
    const int fd = openDir(staging);
    if (fd < 0) {
      if (errno == ENOENT) continue;  // removed meanwhile: try again
      // Not a folder (a file or symlink someone put there): not ours to remove.
      fs::remove_all(tmp, ec);
      throw OutputTaken("'" + staging.string() + "' exists and is not a rolab staging folder; remove it", false);
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      fs::remove_all(tmp, ec);
      throw OutputTaken("another rolab process is writing '" + final_dir.string() + "' (its staging folder '" +
                            staging.string() + "' is in use); wait for it or choose another output folder",
                        true);
    }
    if (sameInode(fd, staging)) {
      const fs::path aside = staging.string() + ".stale-" + std::to_string(::getpid());
      fs::remove_all(aside, ec);
      if (::rename(staging.c_str(), aside.c_str()) == 0) fs::remove_all(aside, ec);
    }
    ::close(fd);
  }
}

void StagedDir::commit() {
  // RENAME_NOREPLACE: a FINAL that appeared while this process worked is never replaced or merged.
  if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, final_dir.c_str(), RENAME_NOREPLACE) != 0) {
    const int err = errno;
    if (err == EEXIST)
      throw OutputTaken("output folder '" + final_dir.string() + "' appeared while this command ran; nothing was written into it",
                        false);
    throw std::runtime_error("cannot rename '" + staging.string() + "' to '" + final_dir.string() + "': " + reason(err));
  }
  committed = true;
  if (lock_fd_ >= 0) ::close(lock_fd_);
  lock_fd_ = -1;
}

StagedDir::~StagedDir() {
  std::error_code ec;
  if (!committed) fs::remove_all(staging, ec);
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

}  // namespace rolab::tools
