#pragma once
/// @file render_options.h
/// @brief What a run draws and writes beside its numbers (scenario key output): video, frames,
/// layout, belief log, GIF, plots. Filled and validated by the YAML loader (scenarios/); each
/// key's allowed range and meaning: `rolab keys output`.
#include <cstdint>

namespace rolab {

/// How several estimators share a frame (output.layout).
enum class FrameLayout : std::uint8_t {
  kOverlay,     ///< "overlay": all estimators drawn in one view
  kSideBySide,  ///< "side-by-side": one panel per estimator (same world window), truth in each
};

/// Where each panel's legend (the key of the symbols drawn in it) goes (output.legend).
enum class LegendMode : std::uint8_t {
  kAuto,    ///< "auto": in the letterbox when the panel has one wide enough, else as kCorner
  kOff,     ///< "off": no legend
  kCorner,  ///< "corner": inside the world window, in the corner (of four) that covers the fewest drawn items
};

/// When a run writes beliefs.bin (render/belief_log.h), for `rolab render RUN_DIR`.
enum class BeliefLogMode : std::uint8_t {
  kAuto,  ///< "auto": when video is on (then the log is what the frames are drawn from anyway)
  kOn,    ///< "true": always, one record every every_n_steps steps
  kOff,   ///< "false": never
};

struct OutputConfig {
  bool video = true;      ///< write frames/ and video.mp4
  bool frames = false;    ///< also keep the PNG frame sequence (when video is on); video.mp4 holds the same frames
  int width = 1280;       ///< [px]
  int height = 720;       ///< [px]
  double fps = 10.0;      ///< [1/s]
  int every_n_steps = 1;  ///< draw one frame every N simulation steps
  FrameLayout layout = FrameLayout::kOverlay;
  BeliefLogMode log_beliefs = BeliefLogMode::kAuto;
  bool gif = false;       ///< also write video.gif (when video is on)
  bool plots = true;      ///< run tools/plot_run.py on the run folder (needs python3-matplotlib)
  LegendMode legend = LegendMode::kAuto;
};

}  // namespace rolab
