#pragma once
/// @file cli.h
/// @brief For tests that run the rolab binary: one command runner (and the common scratch folder).
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/scratch_dir.h"

namespace rolab::test {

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
