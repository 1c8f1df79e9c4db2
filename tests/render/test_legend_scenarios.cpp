/// The legend of real frames covers no beacon: the default scenario, indoor_nlos and the Blanco
/// replica side by side are run (no video; their belief logs are the scenes their frames are drawn
/// from), and in every logged frame the box legendPlacements() gives each panel is checked against
/// the screen boxes of the beacon markers computed from the scene (true beacon squares and beacon
/// estimate markers), not against pixels. The issue that asked for this saw the legend over beacon 2
/// of the default scenario, 5 of indoor_nlos and 6 of the Blanco panels.
#include <gtest/gtest.h>

#include <string>

#include "render/belief_log.h"
#include "render/detail/layout.h"
#include "render/renderer.h"
#include "tests/support/cli.h"
#include "tests/support/scratch_dir.h"

namespace rolab::render {
namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";
const std::string kScenarios = std::string(ROLAB_SOURCE_DIR) + "/scenarios/";

struct Case {
  const char* scenario;
  const char* layout;
};

class LegendInScenario : public ::testing::TestWithParam<Case> {};

TEST_P(LegendInScenario, CoversNoBeaconMarker) {
  rolab::test::ScratchDir tmp;
  const std::string run = (tmp.path() / "run").string();
  const rolab::test::CommandResult r = rolab::test::runCommand(
      kRolab + " run " + kScenarios + GetParam().scenario + ".yaml --quiet --no-video --no-plots --set output.log_beliefs=true" +
      " --set output.layout=" + GetParam().layout + " --out " + run);
  ASSERT_EQ(r.status, 0) << r.err;
  BeliefLogReader reader(tmp.path() / "run" / kBeliefLogFile);
  const BeliefLogHeader& h = reader.header();
  LogSceneBuilder scenes(h);
  const RenderStyle style;
  long frames = 0, legends = 0;
  while (auto rec = reader.next()) {
    const RenderScene scene = scenes.next(*rec);
    const std::vector<detail::LegendPlacement> placed = legendPlacements(scene, h.width, h.height, style);
    const std::vector<detail::FramePanel> panels = detail::framePanels(scene, h.width, h.height);
    ASSERT_EQ(placed.size(), panels.size());
    for (std::size_t k = 0; k < panels.size(); ++k) {
      const detail::PanelRect& pr = panels[k].rect;
      const detail::PixelBox& legend = placed[k].box;
      if (legend.empty()) continue;
      ++legends;
      const double ui = std::max(0.5, pr.height / 720.0);  // RenderStyle::ui_scale 0: height / 720
      const Vec2 offset(pr.x, pr.y);
      const auto check = [&](const Vec2& world, double half, const std::string& what) {
        const Vec2 c = worldToPixel(scene, pr.width, pr.height, world) + offset;
        const detail::PixelBox marker{c.x() - half, c.y() - half, c.x() + half, c.y() + half};
        EXPECT_FALSE(legend.overlaps(marker)) << GetParam().scenario << " step " << scene.step << " panel " << k << ": legend ["
                                               << legend.x0 << ", " << legend.y0 << ", " << legend.x1 << ", " << legend.y1
                                               << "] covers " << what;
      };
      for (const KnownBeacon& b : scene.true_beacons) check(b.position, 0.5 * style.beacon_size_px * ui, "beacon " + std::to_string(b.id.value));
      for (std::size_t i : panels[k].layers) {
        for (const BeaconEstimate& b : scene.layers[i].snapshot.estimate.beacons) {
          check(b.mean, style.marker_size_px * ui, "the estimate of beacon " + std::to_string(b.id.value));
        }
      }
    }
    if (HasFailure()) return;  // one frame's report is enough
    ++frames;
  }
  EXPECT_GT(frames, 50);
  EXPECT_GT(legends, 0);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, LegendInScenario,
                         ::testing::Values(Case{"default", "side-by-side"}, Case{"indoor_nlos", "side-by-side"},
                                           Case{"blanco_replica", "side-by-side"}),
                         [](const ::testing::TestParamInfo<Case>& c) { return std::string(c.param.scenario); });

}  // namespace
}  // namespace rolab::render
