#pragma once
/// @file render_cmd.h
/// @brief `rolab render RUN_DIR`: frames, video and GIF drawn again from a run folder's belief log
/// (render/belief_log.h).
#include <string>
#include <vector>

namespace rolab::tools {

/// rolab render RUN_DIR [--layout overlay|side-by-side] [--fps F] [--width W --height H] [--gif]
/// [--every N] [--out DIR] [--no-frames] [--quiet]. Exit status 0, 1 (failure while drawing or
/// encoding), 2 (bad usage or a bad run folder; nothing written).
int renderCommand(const std::vector<std::string>& args);

}  // namespace rolab::tools
