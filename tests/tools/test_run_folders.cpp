// Run folders under concurrency, kills and odd --out spellings, as a user meets them: the real
// binary, real signals. A run is held in its last stage (the plot script, named by
// ROLAB_PLOT_RUN_SCRIPT) while its staging folder exists, so every race below is forced, not hoped for.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/cli.h"

namespace fs = std::filesystem;

namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";
const std::string kShort = std::string(ROLAB_SOURCE_DIR) + "/tests/tools/short.yaml";

using rolab::test::ScratchDir;

std::string slurp(const fs::path& p) { return rolab::test::readBytes(p); }

/// A plot script that records its pid in PIDS/<pid> and waits while the file HOLD exists.
struct HeldPlots {
  fs::path script, pids, hold;
  explicit HeldPlots(const fs::path& dir) : script(dir / "hold.py"), pids(dir / "pids"), hold(dir / "HOLD") {
    fs::create_directories(pids);
    std::ofstream(hold) << "x";
    std::ofstream(script) << "import os, sys, time\n"
                             "p = os.path.join(" << '"' << pids.string() << '"' << ", str(os.getpid()))\n"
                             "open(p + '.tmp', 'w').close(); os.rename(p + '.tmp', p)\n"
                             "while os.path.exists(" << '"' << hold.string() << '"' << "): time.sleep(0.02)\n";
  }
  std::vector<pid_t> started() const {
    std::vector<pid_t> out;
    for (const auto& e : fs::directory_iterator(pids))
      if (e.path().extension() != ".tmp") out.push_back(static_cast<pid_t>(std::stol(e.path().filename().string())));
    return out;
  }
  /// Waits until `n` plot children have started (a deadline, not a timing assertion).
  bool waitFor(std::size_t n) const {
    for (int i = 0; i < 6000; ++i) {
      if (started().size() >= n) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  void release() const { fs::remove(hold); }
};

/// `rolab ARGS` started in `cwd` with stdout/stderr into files; the plot script is `plots`.
struct Child {
  pid_t pid = -1;
  fs::path out, err;
  Child(const std::vector<std::string>& args, const fs::path& cwd, const HeldPlots& plots, const std::string& tag)
      : out(cwd / (tag + ".out")), err(cwd / (tag + ".err")) {
    pid = fork();
    if (pid == 0) {
      if (chdir(cwd.c_str()) != 0) _exit(125);
      setenv("ROLAB_PLOT_RUN_SCRIPT", plots.script.c_str(), 1);
      if (!freopen(out.c_str(), "w", stdout) || !freopen(err.c_str(), "w", stderr)) _exit(125);
      std::vector<char*> argv{const_cast<char*>(kRolab.c_str())};
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(kRolab.c_str(), argv.data());
      _exit(127);
    }
  }
  /// The exit status, -SIG when killed by a signal.
  int wait() {
    int st = 0;
    while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
  }
};

bool processGone(pid_t pid) {
  for (int i = 0; i < 1000; ++i) {
    if (kill(pid, 0) != 0 && errno == ESRCH) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

std::vector<std::string> runArgs(const std::string& extra_out, const std::string& seed) {
  std::vector<std::string> a{"run", kShort, "--quiet", "--no-video", "--seed", seed};
  if (!extra_out.empty()) {
    a.push_back("--out");
    a.push_back(extra_out);
  }
  return a;
}

// Two runs into one --out: the second is refused while the first writes (before, it deleted the
// first's staging folder and the survivor mixed files of both seeds). SIGTERM then ends the first
// with status 130, its staging folder and its plot child gone.
TEST(RunFolders, ASecondRunIntoABusyOutIsRefusedAndSigtermCleansUp) {
  ScratchDir tmp;
  HeldPlots plots(tmp.path());
  Child first(runArgs("c", "1"), tmp.path(), plots, "first");
  ASSERT_TRUE(plots.waitFor(1)) << slurp(first.err);
  ASSERT_TRUE(fs::is_directory(tmp.path() / "c.partial"));
  const std::string yaml_before = slurp(tmp.path() / "c.partial" / "scenario.yaml");

  const rolab::test::CommandResult second =
      rolab::test::runCommand("cd " + tmp.path().string() + " && " + kRolab + " run " + kShort + " --quiet --seed 2 --out c");
  EXPECT_EQ(second.status, 2) << second.err;
  EXPECT_NE(second.err.find("another rolab process is writing 'c'"), std::string::npos) << second.err;
  EXPECT_EQ(slurp(tmp.path() / "c.partial" / "scenario.yaml"), yaml_before);  // untouched

  const pid_t plot = plots.started().front();
  kill(first.pid, SIGTERM);
  EXPECT_EQ(first.wait(), 130) << slurp(first.err);
  EXPECT_NE(slurp(first.err).find("interrupted"), std::string::npos) << slurp(first.err);
  EXPECT_FALSE(fs::exists(tmp.path() / "c"));
  EXPECT_FALSE(fs::exists(tmp.path() / "c.partial"));
  EXPECT_TRUE(processGone(plot));
}

// Without --out, a second run of the same scenario and seed takes the next number instead of
// failing on the first's staging folder; both folders are whole and equal where the seed decides.
TEST(RunFolders, ConcurrentDefaultFoldersGetNumbers) {
  ScratchDir tmp;
  HeldPlots plots(tmp.path());
  Child a(runArgs("", "1"), tmp.path(), plots, "a");
  ASSERT_TRUE(plots.waitFor(1)) << slurp(a.err);
  Child b(runArgs("", "1"), tmp.path(), plots, "b");
  ASSERT_TRUE(plots.waitFor(2)) << slurp(b.err);
  plots.release();
  EXPECT_EQ(a.wait(), 0) << slurp(a.err);
  EXPECT_EQ(b.wait(), 0) << slurp(b.err);
  EXPECT_EQ(slurp(a.out), "runs/short-seed1\n");
  EXPECT_EQ(slurp(b.out), "runs/short-seed1-2\n");
  for (const char* f : {"scenario.yaml", "dataset/TD.txt", "estimates/ekf-loc.tum"})
    EXPECT_EQ(slurp(tmp.path() / "runs/short-seed1" / f), slurp(tmp.path() / "runs/short-seed1-2" / f)) << f;
  EXPECT_FALSE(fs::exists(tmp.path() / "runs/short-seed1.partial"));
}

// SIGKILL cannot be cleaned up after; the plot child dies with its parent, and the next run into
// the same folder recognises the staging folder as stale (its lock died with the process).
TEST(RunFolders, AKilledRunLeavesNoChildAndTheNextRunReplacesItsStaging) {
  ScratchDir tmp;
  HeldPlots plots(tmp.path());
  Child killed(runArgs("c", "1"), tmp.path(), plots, "killed");
  ASSERT_TRUE(plots.waitFor(1)) << slurp(killed.err);
  const pid_t plot = plots.started().front();
  kill(killed.pid, SIGKILL);
  EXPECT_EQ(killed.wait(), -SIGKILL);
  EXPECT_TRUE(processGone(plot));
  ASSERT_TRUE(fs::is_directory(tmp.path() / "c.partial"));
  plots.release();
  const auto r = rolab::test::runCommand("cd " + tmp.path().string() + " && ROLAB_PLOT_RUN_SCRIPT=" +
                                         plots.script.string() + " " + kRolab + " run " + kShort +
                                         " --quiet --no-video --seed 1 --out c");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(tmp.path() / "c" / "metrics.json"));
  EXPECT_FALSE(fs::exists(tmp.path() / "c.partial"));
}

// --out spellings that used to fail only after the whole run (and leave a folder that blocked the
// retry) are handled before any work: a trailing slash means the folder, an empty name or a
// dangling symlink is refused with exit status 2 and nothing written.
TEST(RunFolders, OutSpellingsAreSettledBeforeTheRun) {
  ScratchDir tmp;
  const std::string cd = "cd " + tmp.path().string() + " && " + kRolab + " run " + kShort + " --quiet --no-video --no-plots";
  const auto slash = rolab::test::runCommand(cd + " --out c/");
  EXPECT_EQ(slash.status, 0) << slash.err;
  EXPECT_EQ(slash.out, "c\n");
  EXPECT_TRUE(fs::is_regular_file(tmp.path() / "c" / "metrics.json"));
  EXPECT_FALSE(fs::exists(tmp.path() / "c" / ".partial"));

  const auto empty = rolab::test::runCommand(cd + " --out ''");
  EXPECT_EQ(empty.status, 2);
  EXPECT_NE(empty.err.find("--out expects a folder path, got an empty string"), std::string::npos) << empty.err;

  fs::create_symlink(tmp.path() / "nowhere", tmp.path() / "dangling");
  const auto link = rolab::test::runCommand(cd + " --out dangling");
  EXPECT_EQ(link.status, 2);
  EXPECT_NE(link.err.find("'dangling' already exists"), std::string::npos) << link.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "dangling.partial"));

  std::ofstream(tmp.path() / "d.partial") << "someone's file";
  const auto file = rolab::test::runCommand(cd + " --out d");
  EXPECT_EQ(file.status, 2);
  EXPECT_NE(file.err.find("is not a rolab staging folder"), std::string::npos) << file.err;
  EXPECT_EQ(slurp(tmp.path() / "d.partial"), "someone's file");
  EXPECT_FALSE(fs::exists(tmp.path() / "d"));

  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.path())) ++entries;
  EXPECT_EQ(entries, 3u);  // c, dangling, d.partial: no debris of the refused runs
}

}  // namespace

// One rule for output folders in every command that writes one (tools/commands.h claimOutputDir):
// a taken default name gets the next number, a taken --out is refused with status 2 and nothing
// written. `table` and `render` refused a taken default name before (run numbered it).
TEST(RunFolders, EveryCommandNumbersATakenDefaultAndRefusesATakenOut) {
  ScratchDir tmp;
  const std::string cd = "cd " + tmp.path().string() + " && " + kRolab + " ";
  const auto run = rolab::test::runCommand(cd + "run " + kShort +
                                           " --quiet --no-video --no-plots --set output.log_beliefs=true --out r");
  ASSERT_EQ(run.status, 0) << run.err;

  const auto render1 = rolab::test::runCommand(cd + "render r --no-frames --quiet");
  const auto render2 = rolab::test::runCommand(cd + "render r --no-frames --quiet");
  EXPECT_EQ(render1.status, 0) << render1.err;
  EXPECT_EQ(render2.status, 0) << render2.err;
  EXPECT_EQ(render1.out, "r/render\n");
  EXPECT_EQ(render2.out, "r/render-2\n");
  EXPECT_TRUE(fs::is_regular_file(tmp.path() / "r" / "render-2" / "video.mp4"));
  const auto render_out = rolab::test::runCommand(cd + "render r --no-frames --quiet --out r/render");
  EXPECT_EQ(render_out.status, 2);
  EXPECT_NE(render_out.err.find("'r/render' already exists"), std::string::npos) << render_out.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "r" / "render-3"));

  for (int k = 0; k < 2; ++k) {
    const auto table = rolab::test::runCommand(cd + "table " + kShort + " --seeds 1 --quiet");
    EXPECT_EQ(table.status, 0) << table.err;
  }
  EXPECT_TRUE(fs::is_regular_file(tmp.path() / "runs" / "table-short" / "table.csv"));
  EXPECT_TRUE(fs::is_regular_file(tmp.path() / "runs" / "table-short-2" / "table.csv"));
  const auto table_out = rolab::test::runCommand(cd + "table " + kShort + " --seeds 1 --quiet --out runs/table-short");
  EXPECT_EQ(table_out.status, 2);
  EXPECT_NE(table_out.err.find("'runs/table-short' already exists"), std::string::npos) << table_out.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "runs" / "table-short-3"));
  EXPECT_FALSE(fs::exists(tmp.path() / "runs" / "table-short.partial"));
}
