// rbpf_memory: peak resident memory of an RBPF range-only SLAM run, with copy-on-write beacon maps
// (the default) and with deep copies of every map at resampling (rbpf.deep_copy_maps), each run in
// a child process of its own so that each peak is that run's alone.
//
// The run (fixed, in code; the geometry of Blanco et al. 2008 scaled up): a robot drives a circle of
// radius 5 m around the origin at 0.4 m/s for `--duration` s (0.1 s frames, α-model odometry
// noise), ranging by UWB (σ = 0.1 m, 2 Hz, every beacon within 8 m) `--beacons` beacons on a
// sunflower spiral of radius 12 m, none known; the RBPF (`--particles`, Monte-Carlo rings by
// default, 10 samples per metre of ring) maps them from the known start pose.
//
// Per run it prints peak RSS (getrusage ru_maxrss of the child, as the kernel accounts it: the
// binary and libraries included), the RSS before the filter was built, and the beacon beliefs
// held by the particles' maps: distinct objects (shared ones counted once) against particle ×
// beacon entries, and the bytes of their samples (weights; the shared ring positions and survivor
// indices once each), modes and range histories, at the end and at
// the frame where that byte count peaked. Then, with --maps both, the deep/cow ratios.
//
//   build/bin/rbpf_memory                       # both, 1000 particles, 50 beacons
//   build/bin/rbpf_memory --maps cow --particles 100 --representation sog
// Output is deterministic for a seed except for the RSS figures. Exit status 2 on bad arguments.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include "core/estimate.h"
#include "estimator/beacon_pdf.h"
#include "estimator/options.h"
#include "estimator/rbpf_slam.h"
#include "sim/sim_options.h"
#include "sim/simulated_source.h"

namespace {

using namespace rolab;

struct Options {
  std::string maps = "both";  // cow, deep or both
  int particles = 1000;
  int beacons = 50;
  double duration_s = 80.0;
  BeaconRepresentation representation = BeaconRepresentation::kSamples;
  std::uint64_t seed = 1;
  int threads = 1;
  double ess_threshold = RbpfConfig{}.ess_threshold;
  double max_range_m = 8.0;
};

const char* kUsage =
    "usage: rbpf_memory [--maps cow|deep|both] [--particles N] [--beacons M] [--duration S]\n"
    "                   [--representation mc|sog] [--seed K] [--threads T] [--ess-threshold E]\n"
    "                   [--max-range R]\n"
    "Peak RSS of a simulated RBPF SLAM run with copy-on-write maps and/or deep copies at resampling.\n"
    "Defaults: --maps both --particles 1000 --beacons 50 --duration 80 --representation mc --seed 1 --threads 1\n"
    "          --ess-threshold 0.5 (rbpf.ess_threshold) --max-range 8 (UWB reach, m)\n";

[[noreturn]] void usageError(const std::string& what) {
  std::fprintf(stderr, "rbpf_memory: %s\n%s", what.c_str(), kUsage);
  std::exit(2);
}

long parseLong(std::string_view flag, const char* v, long min) {
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  if (end == v || *end != '\0' || x < min)
    usageError(std::string(flag) + " expects an integer >= " + std::to_string(min) + ", got '" + v + "'");
  return x;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (i + 1 >= argc) usageError("missing value after " + std::string(a));
    const char* v = argv[++i];
    if (a == "--maps") {
      o.maps = v;
      if (o.maps != "cow" && o.maps != "deep" && o.maps != "both")
        usageError("--maps expects cow, deep or both, got '" + o.maps + "'");
    } else if (a == "--particles") {
      o.particles = static_cast<int>(parseLong(a, v, 1));
    } else if (a == "--beacons") {
      o.beacons = static_cast<int>(parseLong(a, v, 1));
    } else if (a == "--duration") {
      char* end = nullptr;
      o.duration_s = std::strtod(v, &end);
      if (end == v || *end != '\0' || !(o.duration_s > 0.0))
        usageError(std::string("--duration expects seconds > 0, got '") + v + "'");
    } else if (a == "--representation") {
      const std::string_view r = v;
      if (r == "mc") {
        o.representation = BeaconRepresentation::kSamples;
      } else if (r == "sog") {
        o.representation = BeaconRepresentation::kMixture;
      } else {
        usageError(std::string("--representation expects mc or sog, got '") + v + "'");
      }
    } else if (a == "--seed") {
      o.seed = static_cast<std::uint64_t>(parseLong(a, v, 0));
    } else if (a == "--ess-threshold" || a == "--max-range") {
      char* end = nullptr;
      const double x = std::strtod(v, &end);
      const bool ess = a == "--ess-threshold";
      if (end == v || *end != '\0' || !(x > 0.0) || (ess && x > 1.0))
        usageError(std::string(a) + (ess ? " expects a value in (0, 1]" : " expects metres > 0") + ", got '" + v + "'");
      (ess ? o.ess_threshold : o.max_range_m) = x;
    } else if (a == "--threads") {
      o.threads = static_cast<int>(parseLong(a, v, 0));
    } else {
      usageError("unknown option " + std::string(a));
    }
  }
  return o;
}

SimConfig simConfig(const Options& o) {
  SimConfig c;
  c.dt_s = 0.1;
  c.duration_s = o.duration_s;
  c.world.bounds_min = {-14.0, -14.0};
  c.world.bounds_max = {14.0, 14.0};
  c.robot.start = Pose2(5.0, 0.0, 0.5 * M_PI);
  c.robot.path.kind = PathKind::kCircle;
  c.robot.path.center = Vec2::Zero();
  c.robot.path.radius_m = 5.0;
  c.robot.speed_mps = 0.4;
  c.robot.max_turn_rate_radps = 1.0;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int j = 0; j < o.beacons; ++j) {
    const double r = 12.0 * std::sqrt((j + 0.5) / o.beacons);
    const double a = golden * j;
    c.beacons.push_back({static_cast<std::uint32_t>(j + 1), {r * std::cos(a), r * std::sin(a)}});
  }
  c.uwb.rate_hz = 2.0;
  c.uwb.sigma_m = 0.1;
  c.uwb.max_range_m = o.max_range_m;
  return c;
}

/// The beliefs the maps hold, shared ones once.
struct BeliefCount {
  std::size_t entries = 0;   // particle × beacon map entries
  std::size_t distinct = 0;  // distinct BeaconPdf objects
  std::size_t bytes = 0;     // objects plus their samples, modes and range histories
};

BeliefCount countBeliefs(const RbpfSlam& pf, std::unordered_set<const BeaconPdf*>& seen) {
  seen.clear();
  std::unordered_set<const void*> shared;  // ring positions and survivor indices, each counted once
  BeliefCount c;
  for (const RbpfParticle& p : pf.particles()) {
    for (const BeaconMap::Entry& e : p.map.entries()) {
      ++c.entries;
      const BeaconPdf* b = e.second.get();
      if (!seen.insert(b).second) continue;
      c.bytes += sizeof(BeaconPdf) + b->ownedSampleBytes() + b->rangeHistory().size() * sizeof(BeaconPdf::RangeRecord);
      b->visitShared([&](const void* block, std::size_t bytes) {
        if (shared.insert(block).second) c.bytes += bytes;
      });
      if (b->kind() == BeaconPdf::Kind::kMixture) c.bytes += b->modes().size() * sizeof(Gaussian2);
    }
  }
  c.distinct = seen.size();
  return c;
}

long maxRssKiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

/// One run in this process; prints its line and returns 0.
int runOnce(const Options& o, bool deep) {
  const SimConfig sim_config = simConfig(o);
  sim::SimulatedSource source(sim_config, o.seed);
  EkfConfig shared;
  shared.range_sigma_m = sim_config.uwb.sigma_m;
  shared.motion = sim_config.odometry;
  RbpfConfig cfg;
  cfg.particles = o.particles;
  cfg.representation = o.representation;
  cfg.threads = o.threads;
  cfg.ess_threshold = o.ess_threshold;
  cfg.deep_copy_maps = deep;
  const long rss_before = maxRssKiB();
  RbpfSlam pf(shared, cfg);
  EstimatorInit init;
  init.initial_pose = sim_config.robot.start;
  init.robot_radio = source.info().robot_radio;
  init.seed = o.seed;
  pf.reset(init);

  std::unordered_set<const BeaconPdf*> seen;
  seen.reserve(static_cast<std::size_t>(o.particles) * static_cast<std::size_t>(o.beacons) * 2);
  BeliefCount peak, after_resampling;
  std::size_t frames = 0, ranges = 0;
  double belief_bytes_sum = 0.0, peak_time_s = 0.0, first_resampling_s = -1.0;
  while (auto frame = source.next()) {
    ranges += frame->ranges.size();
    pf.process(*frame);
    ++frames;
    const BeliefCount c = countBeliefs(pf, seen);
    belief_bytes_sum += static_cast<double>(c.bytes);
    if (c.bytes > peak.bytes) {
      peak = c;
      peak_time_s = frame->time_s;
    }
    if (first_resampling_s < 0.0 && pf.resampleCount() > 0) {
      first_resampling_s = frame->time_s;
      after_resampling = c;
    }
  }
  const BeliefCount end = countBeliefs(pf, seen);
  const Estimate e = pf.estimate();
  std::printf(
      "maps=%s particles=%d beacons=%d frames=%zu ranges=%zu resamplings=%ld mapped=%zu "
      "peak_rss_kib=%ld rss_before_filter_kib=%ld "
      "end_entries=%zu end_distinct=%zu end_belief_kib=%.0f "
      "peak_entries=%zu peak_distinct=%zu peak_belief_kib=%.0f peak_at_s=%.1f mean_belief_kib=%.0f "
      "first_resampling_s=%.1f then_distinct=%zu then_belief_kib=%.0f pose_x=%.6f pose_y=%.6f\n",
      deep ? "deep" : "cow", o.particles, o.beacons, frames, ranges, pf.resampleCount(), e.beacons.size(),
      maxRssKiB(), rss_before, end.entries, end.distinct, end.bytes / 1024.0, peak.entries, peak.distinct,
      peak.bytes / 1024.0, peak_time_s, frames > 0 ? belief_bytes_sum / static_cast<double>(frames) / 1024.0 : 0.0,
      first_resampling_s, after_resampling.distinct, after_resampling.bytes / 1024.0, e.pose.x, e.pose.y);
  std::fflush(stdout);
  return 0;
}

/// Runs one mode in a child process; returns the child's peak RSS [KiB] from wait4, or -1.
long runChild(const Options& o, bool deep) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("rbpf_memory: fork");
    return -1;
  }
  if (pid == 0) std::_Exit(runOnce(o, deep));
  int status = 0;
  rusage u{};
  if (wait4(pid, &status, 0, &u) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "rbpf_memory: the %s run failed\n", deep ? "deep" : "cow");
    return -1;
  }
  return u.ru_maxrss;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  if (o.maps != "both") return runOnce(o, o.maps == "deep");
  const long cow = runChild(o, false);
  const long deep = runChild(o, true);
  if (cow <= 0 || deep <= 0) return 1;
  std::printf("peak RSS: copy-on-write %.1f MiB, deep copies %.1f MiB, deep/cow %.2f\n", cow / 1024.0,
              deep / 1024.0, static_cast<double>(deep) / static_cast<double>(cow));
  return 0;
}
