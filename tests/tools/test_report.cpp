// report.html of run, replay and compare folders (tools/report.h), as the real binary writes them:
// self-contained (nothing fetched, no file referenced), holding metrics.json's numbers cell by cell.
// The browser's view of the same pages is tests/tools/test_report_chromium.py.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "eval/json.h"
#include "tests/support/cli.h"

namespace fs = std::filesystem;
using rolab::eval::Json;

namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";
const std::string kShort = std::string(ROLAB_SOURCE_DIR) + "/tests/tools/short.yaml";
const std::string kLabyrinth = std::string(ROLAB_SOURCE_DIR) + "/tests/data/labyrinth-uwb";

using rolab::test::ScratchDir;
using Result = rolab::test::CommandResult;

Result rolab(const std::string& args) { return rolab::test::runCommand(kRolab + " " + args); }

/// The value of attribute `name` inside the tag text `tag` (entities &quot; &amp; &lt; &gt; &#39; decoded).
std::string attribute(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const auto at = tag.find(key);
  if (at == std::string::npos) return {};
  const auto from = at + key.size();
  std::string v = tag.substr(from, tag.find('"', from) - from);
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] != '&') {
      out += v[i];
      continue;
    }
    const auto semi = v.find(';', i);
    const std::string ent = v.substr(i, semi - i + 1);
    out += ent == "&quot;" ? "\"" : ent == "&amp;" ? "&" : ent == "&lt;" ? "<" : ent == "&gt;" ? ">" : "'";
    i = semi;
  }
  return out;
}

struct Cell {
  std::string run, col, key, value, shown;
};

/// Every <td> carrying data-key in `html`, in order.
std::vector<Cell> cells(const std::string& html) {
  std::vector<Cell> out;
  for (std::size_t at = html.find("<td"); at != std::string::npos; at = html.find("<td", at + 3)) {
    const auto close = html.find('>', at);
    const std::string tag = html.substr(at, close - at);
    if (tag.find(" data-key=\"") == std::string::npos) continue;
    const auto end = html.find("</td>", close);
    out.push_back({attribute(tag, "data-run"), attribute(tag, "data-col"), attribute(tag, "data-key"),
                   attribute(tag, "data-value"), html.substr(close + 1, end - close - 1)});
  }
  return out;
}

/// Every value of src="..." and href="..." in `html`.
std::vector<std::string> references(const std::string& html) {
  std::vector<std::string> out;
  for (const std::string key : {" src=\"", " href=\""}) {
    for (std::size_t at = html.find(key); at != std::string::npos; at = html.find(key, at + 1)) {
      const auto from = at + key.size();
      out.push_back(html.substr(from, std::min<std::size_t>(64, html.find('"', from) - from)));
    }
  }
  return out;
}

/// Self-contained: no URL a browser would fetch, every reference a data: URI.
void expectSelfContained(const std::string& html) {
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  for (const std::string& r : references(html)) EXPECT_EQ(r.rfind("data:", 0), 0u) << "references " << r;
}

/// Each scalar metric of every estimator of `metrics` is a cell (run `run`, column = estimator,
/// key = the metric) whose data-value is the JSON text and whose shown text is that number to 6
/// significant digits, or "-" for null. Returns how many were checked.
int expectMetricsInTable(const std::vector<Cell>& table, const Json& metrics, const std::string& run) {
  std::map<std::string, const Cell*> by;
  for (const Cell& c : table) by[c.run + "|" + c.col + "|" + c.key] = &c;
  int checked = 0;
  for (const auto& [label, m] : metrics.find("estimators")->members()) {
    for (const auto& [key, v] : m.members()) {
      if (!v.isNumber() && !v.isNull()) continue;
      const auto it = by.find(run + "|" + label + "|" + key);
      if (it == by.end()) {
        ADD_FAILURE() << "no cell for " << run << " " << label << " " << key;
        continue;
      }
      ++checked;
      if (v.isNull()) {
        EXPECT_EQ(it->second->value, "null") << key;
        EXPECT_EQ(it->second->shown, "-") << key;
        continue;
      }
      std::string text = v.dump(0);
      text.pop_back();  // dump() ends in a newline
      EXPECT_EQ(it->second->value, text) << key;
      // Shown to 6 significant digits (%.6g): within half a unit of the 6th digit.
      const double shown = std::stod(it->second->shown);
      EXPECT_NEAR(shown, v.number(), 5e-6 * std::abs(v.number()) + 1e-300) << key << " shown " << it->second->shown;
    }
  }
  return checked;
}

TEST(Report, RunReportIsSelfContainedAndHoldsTheMetrics) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "run";
  const Result r = rolab("run " + kShort + " --quiet --set output.frames=false --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::exists(out / "report.html"));
  const std::string html = rolab::test::readBytes(out / "report.html");
  expectSelfContained(html);
  // The video embedded as H.264 in MP4; the plots when matplotlib drew them.
  EXPECT_NE(html.find("<video id=\"video\""), std::string::npos);
  EXPECT_NE(html.find("src=\"data:video/mp4;base64,"), std::string::npos);
  if (fs::exists(out / "plots/ekf-loc_pose.png")) {
    EXPECT_NE(html.find("alt=\"plots/ekf-loc_pose.png\" src=\"data:image/png;base64,"), std::string::npos);
  }
  const Json metrics = Json::parseFile(out / "metrics.json");
  // ekf-loc given the beacons: 12 scalars at least (ATE, aligned, XTE, final, pairs, ms, steps ...).
  EXPECT_GE(expectMetricsInTable(cells(html), metrics, ""), 12);
  // The resolved scenario, the diagnostics box.
  EXPECT_NE(html.find("<h3>scenario.yaml</h3>"), std::string::npos);
  EXPECT_NE(html.find("id=\"diagnostics\""), std::string::npos);
  EXPECT_FALSE(fs::exists(out / "report.html.tmp"));
}

TEST(Report, WrittenWithNoPlotsAndNoVideoToo) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "run";
  ASSERT_EQ(rolab("run " + kShort + " --quiet --no-plots --no-video --out " + out.string()).status, 0);
  const std::string html = rolab::test::readBytes(out / "report.html");
  EXPECT_EQ(html.find("<img"), std::string::npos);
  EXPECT_EQ(html.find("<video"), std::string::npos);
  EXPECT_NE(html.find("No plots in this run folder"), std::string::npos);
  EXPECT_GE(expectMetricsInTable(cells(html), Json::parseFile(out / "metrics.json"), ""), 12);
}

TEST(Report, AVideoOverTheEmbedLimitIsLinkedAndThePageSaysSo) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "run";
  // A limit of 1000 bytes stands in for 50 MB: the short run's video is larger.
  const Result r = rolab::test::runCommand("ROLAB_REPORT_EMBED_LIMIT_BYTES=1000 " + kRolab + " run " + kShort +
                                           " --quiet --no-plots --set output.frames=false --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_GT(fs::file_size(out / "video.mp4"), 1000u);
  const std::string html = rolab::test::readBytes(out / "report.html");
  EXPECT_EQ(html.find("data:video/mp4"), std::string::npos);
  EXPECT_NE(html.find("id=\"video-linked\""), std::string::npos);
  // The one reference that is not a data: URI is the video beside the report.
  EXPECT_EQ(references(html), std::vector<std::string>{"video.mp4"});
  EXPECT_NE(html.find("media-src data: 'self'"), std::string::npos);
}

TEST(Report, ReplayReportHoldsTheDatasetInspectionAndReplayOptions) {
  ScratchDir tmp;
  const fs::path out = tmp.path() / "replay";
  const Result r = rolab("replay " + kLabyrinth + " --estimator ekf-loc --beacons-known --no-plots --quiet --out " +
                         out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string html = rolab::test::readBytes(out / "report.html");
  expectSelfContained(html);
  EXPECT_NE(html.find("<h3>replay.json</h3>"), std::string::npos);
  // What rolab inspect prints first about this folder, and its JSON.
  const Result inspect = rolab("inspect " + kLabyrinth);
  ASSERT_EQ(inspect.status, 0);
  const std::string first_line = inspect.out.substr(0, inspect.out.find('\n'));
  EXPECT_NE(html.find("<pre id=\"inspection\">" + first_line), std::string::npos) << first_line;
  EXPECT_NE(html.find("rolab inspect --json"), std::string::npos);
  // Known beacons: the beacon metrics are null, shown as a dash.
  const Json metrics = Json::parseFile(out / "metrics.json");
  ASSERT_TRUE(metrics.find("estimators")->find("ekf-loc")->find("beacon_rmse_m") == nullptr ||
              metrics.find("estimators")->find("ekf-loc")->find("beacon_rmse_m")->isNull());
  EXPECT_GE(expectMetricsInTable(cells(html), metrics, ""), 12);
}

TEST(Compare, TwoRunsSideBySide) {
  ScratchDir tmp;
  const fs::path a = tmp.path() / "a", b = tmp.path() / "b";
  ASSERT_EQ(rolab("run " + kShort + " --quiet --no-plots --no-video --out " + a.string()).status, 0);
  ASSERT_EQ(rolab("run " + kShort + " --quiet --no-plots --no-video --seed 4 --set sensors.uwb.sigma_m=0.3 --out " +
                  b.string()).status, 0);
  const fs::path out = tmp.path() / "cmp";
  const Result r = rolab("compare " + a.string() + " " + b.string() + "/ --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  // A results table over both runs (rows RUN/ESTIMATOR), the folder's path last.
  EXPECT_NE(r.out.find("a/ekf-loc"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("b/ekf-loc"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.substr(r.out.rfind('\n', r.out.size() - 2) + 1), out.string() + "\n");
  const std::string html = rolab::test::readBytes(out / "report.html");
  expectSelfContained(html);
  const std::vector<Cell> table = cells(html);
  const Json ma = Json::parseFile(a / "metrics.json"), mb = Json::parseFile(b / "metrics.json");
  EXPECT_GE(expectMetricsInTable(table, ma, "a"), 12);
  EXPECT_GE(expectMetricsInTable(table, mb, "b"), 12);
  // The two runs differ (another seed and σ), so the table shows two different ATEs.
  EXPECT_NE(ma.find("estimators")->find("ekf-loc")->number("ate_rmse_m"),
            mb.find("estimators")->find("ekf-loc")->number("ate_rmse_m"));
  const Json list = Json::parseFile(out / "compare.json");
  ASSERT_EQ(list.find("runs")->items().size(), 2u);
  EXPECT_EQ(list.find("runs")->items()[1].text("name"), "b");
  // --quiet: the path alone.
  const Result q = rolab("compare " + a.string() + " " + b.string() + " --quiet --out " + (tmp.path() / "q").string());
  ASSERT_EQ(q.status, 0);
  EXPECT_EQ(q.out, (tmp.path() / "q").string() + "\n");
}

TEST(Compare, BadFoldersAreNamedAndNothingIsWritten) {
  ScratchDir tmp;
  const fs::path a = tmp.path() / "a";
  ASSERT_EQ(rolab("run " + kShort + " --quiet --no-plots --no-video --out " + a.string()).status, 0);
  const fs::path out = tmp.path() / "cmp";
  fs::create_directories(tmp.path() / "empty");
  struct Case {
    std::string args, says;
  };
  const std::vector<Case> cases = {
      {a.string(), "expected at least two run folders"},
      {a.string() + " " + (tmp.path() / "nope").string(), (tmp.path() / "nope").string() + ": no such folder"},
      {a.string() + " " + (tmp.path() / "empty").string(), (tmp.path() / "empty").string() + " is not a run folder"},
      {a.string() + " " + a.string() + " --bogus", "unknown option '--bogus'"},
  };
  for (const Case& c : cases) {
    const Result r = rolab("compare " + c.args + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << c.args;
    EXPECT_NE(r.err.find("rolab compare: " + c.says), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  // An --out that exists is refused, as rolab run refuses it.
  const Result taken = rolab("compare " + a.string() + " " + a.string() + " --out " + a.string());
  EXPECT_EQ(taken.status, 2);
  EXPECT_NE(taken.err.find("(--out)"), std::string::npos) << taken.err;
  // Help: rolab help compare is rolab compare --help, and its usage line lists every option.
  const Result help = rolab("help compare");
  EXPECT_EQ(help.status, 0);
  EXPECT_EQ(help.out, rolab("compare --help").out);
  const std::string usage = help.out.substr(0, help.out.find('\n'));
  for (const char* opt : {"--out DIR", "--quiet"}) EXPECT_NE(usage.find(opt), std::string::npos) << usage;
}

}  // namespace
