#pragma once
/// @file render_cmd.h
/// @brief `rolab render RUN_DIR`: frames, video and GIF drawn again from a run folder's belief log
/// (render/belief_log.h), and the per-run plots (tools/plot_run.py) that `rolab run` makes.
#include <filesystem>
#include <string>
#include <vector>

namespace rolab::tools {

/// rolab render RUN_DIR [--layout overlay|side-by-side] [--fps F] [--width W --height H] [--gif]
/// [--every N] [--out DIR] [--no-frames] [--quiet]. Exit status 0, 1 (failure while drawing or
/// encoding), 2 (bad usage or a bad run folder; nothing written).
int renderCommand(const std::vector<std::string>& args);

/// Runs tools/plot_run.py on `run_dir` (PNGs into run_dir/plots/) with /usr/bin/python3 (or
/// python3 on PATH). The script is found beside the executable (CMake copies it into the binary
/// folder), else in the source tree's tools/ (ROLAB_TOOLS_DIR), or at $ROLAB_PLOT_RUN_SCRIPT.
/// Never throws and never fails the caller: a missing script, python3 or matplotlib prints one
/// warning on stderr, prefixed by `cmd`. Returns true when the plots were written.
bool plotRun(const std::filesystem::path& run_dir, const std::string& cmd);

}  // namespace rolab::tools
