#pragma once
/// @file commands.h
/// @brief The rolab sub-commands. Each returns the process exit status: 0 success, 1 failure
/// during the run, 2 bad usage or bad input (nothing written).
#include <string>
#include <vector>

namespace rolab::tools {
int runCommand(const std::vector<std::string>& args);
int replayCommand(const std::vector<std::string>& args);
}  // namespace rolab::tools
