#pragma once
/// @file cli.h
/// @brief For tests that run the rolab binary: a scratch folder and one command runner.
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace rolab::test {

/// A fresh folder /tmp/<prefix>XXXXXX, removed with everything in it at destruction.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& prefix = "rolab_test_") {
    std::string tmpl = "/tmp/" + prefix + "XXXXXX";
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

struct CommandResult {
  int status = -1;  ///< exit status, -1 when killed by a signal
  std::string out, err;
};

/// Runs `command` through the shell, capturing stdout and stderr (stderr through a scratch file).
inline CommandResult runCommand(const std::string& command) {
  char tmpl[] = "/tmp/rolab_test_err_XXXXXX";
  const int fd = mkstemp(tmpl);
  close(fd);
  CommandResult r;
  FILE* p = popen((command + " 2>" + tmpl).c_str(), "r");
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream in(tmpl, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  std::filesystem::remove(tmpl);
  return r;
}

}  // namespace rolab::test
