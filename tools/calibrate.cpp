#include "tools/calibrate.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "core/format.h"
#include "estimator/smoother.h"
#include "hw/dataset.h"
#include "hw/estimator_start.h"
#include "scenarios/loader.h"
#include "tools/cli.h"
#include "tools/pipeline.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

const char* kCalibrateHelp =
    "usage: rolab calibrate DATASET_DIR [--out FILE] [--beacons-known] [--config FILE]... [--set key=value]...\n"
    "                       [--force]\n"
    "\n"
    "Fits the dataset's range model (scale, offset, sigma, outlier share) and, with --beacons-known, the\n"
    "odometry's noise (the motion alphas) with the batch smoother over the whole run, from the odometry and\n"
    "the ranges alone (the ground truth gives the start pose only, as in rolab replay), and prints a\n"
    "dataset profile: a YAML file of rolab replay's --set keys, each with a comment saying how it was\n"
    "obtained and its 1-sigma uncertainty. Saved as DATASET_DIR/rolab.yaml, rolab replay reads it by\n"
    "default (--no-profile skips it). The odometry's alphas are fitted only against surveyed beacons:\n"
    "without them the odometry is the map's only reference of scale and rotation.\n"
    "\n"
    "  --out FILE        write the profile to FILE (refused when it exists, unless --force) instead of stdout\n"
    "  --beacons-known   give the smoother the surveyed beacons (TL.txt)\n"
    "  --config FILE     start values (a YAML overlay of replay's --set keys), applied in order\n"
    "  --set key=value   a start value or smoother option, e.g. --set smoother.range_calibration_per=sensor\n"
    "  --force           replace an existing --out FILE\n"
    "\n"
    "Exit status: 0 written, 1 the fit failed (said on stderr, nothing written), 2 bad usage or input.\n";

/// "%.6g" of v, or "null".
std::string g6(double v) {
  if (!std::isfinite(v)) return "null";
  std::string s;
  appendFormat(s, "%.6g", v);
  return s;
}

std::string sigmaNote(double s) {
  if (!std::isfinite(s)) return "";
  return ", ±" + g6(s) + " (1 sigma)";
}

double detail(const SmootherReport& r, const std::string& key, bool sigma = false) {
  for (const auto& [k, v] : sigma ? r.calibration_sigma : r.calibration) {
    if (k == key) return v;
  }
  return std::nan("");
}

}  // namespace

int calibrateCommand(const std::vector<std::string>& argv) {
  std::string dataset_dir;
  std::optional<std::string> out;
  bool force = false;
  EstimatorSpec spec;
  hw::Dataset ds;
  try {
    const Args a("calibrate", argv,
                 {{"--beacons-known", "--force", "--help"}, {"--out"}, {"--set", "--config"}});
    if (a.flag("--help")) {
      std::fputs(kCalibrateHelp, stdout);
      return 0;
    }
    if (a.positional().size() != 1) throw UsageError("expects one DATASET_DIR (see rolab calibrate --help)");
    dataset_dir = a.positional()[0];
    out = a.value("--out");
    force = a.flag("--force");
    std::error_code ignored;
    if (out && fs::exists(*out, ignored) && !force)
      throw UsageError("--out " + *out + " exists; give --force to replace it");
    std::vector<scenarios::ConfigFile> files;
    for (const std::string& path : a.values("--config")) files.push_back(scenarios::readConfigFile(path));
    spec = scenarios::replayOptions("smoother", files, a.values("--set")).estimator;
    spec.beacons_known = a.flag("--beacons-known");
    ds = hw::readDataset(dataset_dir);
  } catch (const std::exception& e) {
    return reportFailure("calibrate", e, 2);
  }

  try {
    std::vector<KnownBeacon> tl;
    for (const auto& b : ds.tl) tl.push_back({RadioId(b.id), Vec2(b.x, b.y)});
    EstimatorInit init;
    init.robot_radio = RadioId(ds.robot_radio);
    for (const auto& d : hw::startOnDataset(init, ds, tl)) std::fprintf(stderr, "rolab calibrate: %s\n", d.c_str());
    hw::DatasetSource source(ds, "dataset " + dataset_dir);
    for (const auto& d : source.diagnostics()) std::fprintf(stderr, "rolab calibrate: %s\n", d.c_str());
    if (spec.beacons_known) {
      if (source.info().surveyed.empty())
        throw UsageError("--beacons-known: the dataset has no surveyed beacons (TL.txt)");
      init.known_beacons = source.info().surveyed;
    }
    spec.label = "smoother";
    Smoother smoother(spec);
    smoother.reset(init);
    long frames = 0;
    while (auto f = source.next()) {
      smoother.process(*f);
      ++frames;
    }
    smoother.finish();
    const SmootherReport& r = smoother.solveReport();
    if (r.range_terms == 0) {
      std::fprintf(stderr, "rolab calibrate: no range could be used (%d ignored); nothing written\n", r.ignored_ranges);
      return 1;
    }
    if (!r.covariance_ok) {
      std::fprintf(stderr, "rolab calibrate: the smoother's information matrix is singular: the fit has no "
                           "uncertainty; nothing written\n");
      return 1;
    }
    const SmootherOptions& o = spec.smoother;
    const bool per_key = o.range_calibration_per != RangeCalibrationScope::kGlobal;
    std::string text;
    appendFormat(text,
                 "# rolab dataset profile of %s, written by `rolab calibrate` from the odometry and the ranges\n"
                 "# alone: the batch smoother over %ld frames, %d range terms, %s beacons (the ground truth gives\n"
                 "# the start pose only). `rolab replay DATASET` reads it as DATASET/rolab.yaml.\n",
                 dataset_dir.c_str(), frames, r.range_terms, spec.beacons_known ? "surveyed" : "unknown");
    // The smoother's own keys (smoother, smoother-fixed-lag), written last: its decisions, so that
    // the smoothers reading the profile do not test again what this fit decided.
    std::string smoother_keys;
    text += "range:\n";
    if ((o.estimate_range_scale || o.estimate_range_offset) && r.calibration_kept == 0.0) {
      // Dropped by the smoother's BIC test: no range.scale/offset state exists to report, and the
      // start values (range.scale, range.offset) are the calibration the data support.
      text += "  # scale, offset: none needed, the smoother dropped its range calibration states (BIC: 2 x cost gain " +
              g6(r.calibration_cost_gain) + " below " + g6(r.calibration_cost_threshold) + ")\n";
      // Not written as smoother.estimate_range_scale/offset: false: with unknown beacons an offset
      // trades against the map, and a smoother given the beacons must still see it (Labyrinth: the
      // unknown-beacon fit drops it, and with it stated off `smoother --beacons-known` was 0.109
      // against 0.047 m; its own BIC test decides there).
    } else if (per_key) {
      text += "  # range_calibration_per is not global: the per-key pairs are in the comments below; the global\n"
              "  # scale/offset keys keep their start values\n";
      for (const auto& [k, v] : r.calibration) text += "  # " + k + " = " + g6(v) + sigmaNote(detail(r, k, true)) + "\n";
    } else {
      if (o.estimate_range_scale)
        text += "  scale: " + g6(detail(r, "range_scale")) + "  # smoother range scale state" +
                sigmaNote(detail(r, "range_scale", true)) + "\n";
      if (o.estimate_range_offset)
        text += "  offset: " + g6(detail(r, "range_offset_m")) + "  # [m] smoother range offset state" +
                sigmaNote(detail(r, "range_offset_m", true)) + "\n";
    }
    text += "  sigma_m: " + g6(r.range_sigma_m) + "  # [m] EM fit of a Gaussian + uniform mixture to the range residuals; outlier share " +
            g6(r.outlier_share) + "\n";
    text += "  adapt_sigma: auto  # the filters fit sigma online as by default, from sigma_m\n";
    // A drift beyond 3σ is taken off every reported turn (motion.heading_drift_radps), as the SLAM
    // filters' self-calibration does, rather than estimated again by a state: on the simulated
    // drive with every quirk the RBPF's per-particle drift state ended 1.66 m off where the
    // self-calibration's correction gave 0.23 m.
    const double drift_b = detail(r, "heading_drift_radps"), drift_s = detail(r, "heading_drift_radps", true);
    const bool drift_fitted = o.estimate_heading_drift && r.drift_kept != 0.0;
    const bool drift_significant = drift_fitted && std::isfinite(drift_s) && std::abs(drift_b) > 3.0 * drift_s;
    const std::string drift_line =
        drift_significant ? "  heading_drift_radps: " + g6(drift_b) + "  # [rad/s] the smoother's heading-rate drift" +
                                sigmaNote(drift_s) + ", beyond 3 sigma: taken off every reported turn\n"
                          : std::string();
    if (o.estimate_odometry_noise) {
      // α scales with the standard deviation: √λ of the fitted variance factor.
      const double kd = std::sqrt(r.odometry_lambda_d), kt = std::sqrt(r.odometry_lambda_theta);
      const OdometryNoiseConfig& m = spec.ekf.motion;
      text += "motion:\n"
              "  adapt: auto  # the EKF methods fit the odometry noise online as by default, from these alphas\n";
      text += drift_line;
      const std::string t_note = "  # start value x sqrt(" + g6(r.odometry_lambda_theta) +
                                 "), the variance factor of its turn noise (redundancy " + g6(r.odometry_redundancy_theta) + ")\n";
      if (spec.beacons_known) {
        const std::string d_note = "  # start value x sqrt(" + g6(r.odometry_lambda_d) +
                                   "), the variance factor of the odometry's distance noise (Foerstner, redundancy " +
                                   g6(r.odometry_redundancy_d) + ")\n";
        text += "  alpha_dd: " + g6(m.alpha_dd * kd) + d_note;
        text += "  alpha_dt: " + g6(m.alpha_dt * kd) + d_note;
      } else {
        text += "  # alpha_dd, alpha_dt: not fitted (needs --beacons-known: without surveyed beacons the odometry's\n"
                "  # distance is the map's only reference of scale)\n";
      }
      text += "  alpha_tt: " + g6(m.alpha_tt * kt) + t_note;
      text += "  alpha_td: " + g6(m.alpha_td * kt) + t_note;
      // The slip goes to the smoother's keys below (the filters' α-model has no slip term), with the
      // decision made: the smoother's own test of it depends on the range σ it starts from, and a
      // profile states that σ.
      if (o.lateral_slip_per_m > 0.0 && r.odometry_lambda_slip > 0.0)
        smoother_keys += "  lateral_slip_per_m: " + g6(o.lateral_slip_per_m * std::sqrt(r.odometry_lambda_slip)) +
               "  # [m/m] nominal x sqrt(" + g6(r.odometry_lambda_slip) + "), the variance factor of the sideways slip (redundancy " +
               g6(r.odometry_redundancy_slip) + "); the filters' alpha-model has no slip term\n"
               "  test_slip: false  # the slip was tested here and kept\n";
      else if (o.lateral_slip_per_m > 0.0)
        smoother_keys += "  lateral_slip_per_m: 0  # the data did not ask for more than the nominal sideways slip; the smoother dropped it\n";
    } else {
      text += "# motion.alpha_*: not fitted (smoother.estimate_odometry_noise is false)\n";
      if (!drift_line.empty()) text += "motion:\n" + drift_line;
    }
    if (const double k = detail(r, "distance_scale"); std::isfinite(k))
      text += "# odometry distance scale: " + g6(k) + sigmaNote(detail(r, "distance_scale", true)) +
              " (the smoother's state, kept by its BIC test); the filters have no such key: scale the odometry\n";
    if (o.estimate_heading_drift && r.drift_kept == 0.0) {
      text += "slam:\n  estimate_heading_drift: false  # the smoother dropped its heading-rate drift (BIC: 2 x cost gain " +
              g6(r.drift_cost_gain) + " below ln(n) = " + g6(r.drift_cost_threshold) + ")\n";
      smoother_keys += "  estimate_heading_drift: false  # as slam.estimate_heading_drift\n";
    } else if (o.estimate_heading_drift) {
      text += "slam:\n  estimate_heading_drift: false  # the smoother's heading-rate drift: " + g6(drift_b) + " rad/s" +
              sigmaNote(drift_s) +
              (drift_significant ? ", beyond 3 sigma: corrected (motion.heading_drift_radps), no state" : ", within 3 sigma of 0") +
              "\n";
      smoother_keys += "  estimate_heading_drift: false  # as slam.estimate_heading_drift\n";
    }
    if (!smoother_keys.empty()) text += "smoother:\n" + smoother_keys;
    // The profile is checked as rolab replay will read it.
    (void)scenarios::replayOptions("ekf-loc", {{out ? *out : std::string("profile"), text}}, {});
    if (!out) {
      std::fputs(text.c_str(), stdout);
      return 0;
    }
    writeFileAtomic(*out, text);
    std::printf("%s\n", out->c_str());
    return 0;
  } catch (const UsageError& e) {
    return reportFailure("calibrate", e, 2);
  } catch (const std::exception& e) {
    return reportFailure("calibrate", e, 1);
  }
}

}  // namespace rolab::tools
