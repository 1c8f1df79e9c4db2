#include "tools/inspect.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "core/format.h"
#include "eval/trajectory_metrics.h"
#include "tools/cli.h"
#include "tools/pipeline.h"
#include "tools/staged_dir.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

const char* kInspectHelp =
    "usage: rolab inspect DATASET_DIR [--json FILE]\n"
    "\n"
    "A dataset doctor. Reads a dataset folder (Plaza layout GT/DR/TD/TL.txt and robot.txt, as rolab run\n"
    "writes in RUN/dataset, or the Labyrinth layout) and prints what it holds and what is wrong with it,\n"
    "each finding a sentence with its number and a hint naming the option that addresses it.\n"
    "\n"
    "Without ground truth: duration, rows and rate per stream, per-beacon range counts and spans, time-order\n"
    "problems, gaps, stand-still periods (and the odometry's turn rate there), repeated stamps, colliding\n"
    "ids (the robot's radio listed as a beacon), ranges to radios TL.txt does not list.\n"
    "With ground truth: per beacon and overall the range error (bias, robust scale/offset fit, residual\n"
    "sigma, outlier share), whether the truth's heading agrees with its own direction of travel, the\n"
    "odometry's turn-rate bias and distance scale against the truth, the dead-reckoning error.\n"
    "Definitions and thresholds: hw/dataset_inspection.h.\n"
    "\n"
    "  --json FILE   also write the findings and numbers as JSON (null where a number cannot be computed)\n"
    "\n"
    "Exit status: 0 done (with or without warnings), 1 FILE could not be written, 2 bad usage or bad input.\n";

/// A number for the tables: "-" when it cannot be computed.
std::string num(double v, const char* fmt) {
  if (!std::isfinite(v)) return "-";
  std::string s;
  appendFormat(s, fmt, v);
  return s;
}

/// `text` padded (left-aligned) or right-aligned to `width` characters (ASCII cells).
std::string cell(const std::string& text, std::size_t width, bool right = true) {
  if (text.size() >= width) return text;
  const std::string pad(width - text.size(), ' ');
  return right ? pad + text : text + pad;
}

std::string timeOrder(const hw::TimeOrderStats& s) { return std::to_string(s.reordered); }

eval::Json orderJson(const hw::TimeOrderStats& s) {
  eval::Json j = eval::Json::object();
  j["reordered"] = s.reordered;
  j["backward_jumps"] = s.backward_jumps;
  j["max_jump_s"] = s.backward_jumps > 0 ? eval::Json(s.max_jump_s) : eval::Json();
  return j;
}

eval::Json streamJson(const hw::StreamSummary& s) {
  eval::Json j = eval::Json::object();
  j["rows"] = s.rows;
  j["first_s"] = s.first_s;
  j["last_s"] = s.last_s;
  j["rate_hz"] = s.rate_hz;
  j["median_step_s"] = s.median_step_s;
  j["time_order"] = orderJson(s.order);
  j["repeated_stamps"] = s.repeated_stamps;
  j["gap_threshold_s"] = s.gap_threshold_s;
  j["gap_count"] = s.gaps.size();
  j["gap_total_s"] = s.gapTotal();
  j["longest_gap_s"] = s.longestGap();
  // The first 100 gaps: enough to read, and a pathological file does not make a huge report.
  eval::Json gaps = eval::Json::array();
  for (std::size_t i = 0; i < s.gaps.size() && i < 100; ++i) {
    eval::Json g = eval::Json::array();
    g.push(s.gaps[i].from_s);
    g.push(s.gaps[i].to_s);
    gaps.push(std::move(g));
  }
  j["gaps"] = std::move(gaps);
  return j;
}

eval::Json rangeErrorJson(const hw::RangeError& e, bool per_beacon) {
  eval::Json j = eval::Json::object();
  j["ranges"] = e.ranges;
  j["bias_m"] = e.bias_m;
  j["std_m"] = e.std_m;
  j["scale"] = e.scale;
  j["scale_se"] = e.scale_se;
  j["offset_m"] = e.offset_m;
  j["offset_se_m"] = e.offset_se_m;
  j["sensor_scale"] = e.sensor_scale;
  j["sensor_scale_se"] = e.sensor_scale_se;
  j["sensor_offset_m"] = e.sensor_offset_m;
  j["sensor_offset_se_m"] = e.sensor_offset_se_m;
  j["residual_sigma_m"] = e.residual_sigma_m;
  j["max_abs_residual_m"] = e.max_abs_residual_m;
  j["outlier_threshold_m"] = e.outlier_threshold_m;
  j["outliers"] = e.outliers;
  j["outlier_share"] = e.outlier_share;
  j["fit_iterations"] = e.iterations;
  if (per_beacon) {
    j["global_residual_m"] = e.global_residual_m;
    j["global_residual_se_m"] = e.global_residual_se_m;
  }
  return j;
}

std::string layoutName(const std::string& format) { return format == "labyrinth" ? "Labyrinth" : "Plaza"; }

}  // namespace

hw::PathScorer evalPathScorer() {
  return [](const std::vector<hw::GroundTruthRow>& estimate, const std::vector<hw::GroundTruthRow>& truth) {
    const auto timed = [](const std::vector<hw::GroundTruthRow>& rows) {
      std::vector<eval::TimedPose> out;
      out.reserve(rows.size());
      for (const hw::GroundTruthRow& r : rows) out.push_back({r.time_s, Pose2(r.x, r.y, r.theta)});
      return out;
    };
    const eval::PathMetrics m = eval::pathMetrics(timed(estimate), timed(truth));
    hw::PathErrors e;
    e.pairs = m.pairs;
    e.ate_rmse_m = m.ate_rmse_m;
    e.ate_rmse_aligned_m = m.ate_rmse_aligned_m;
    e.final_error_m = m.final_error_m;
    return e;
  };
}

hw::DatasetInspection inspectWithEval(const hw::Dataset& ds) {
  hw::InspectionOptions options;
  options.score_path = evalPathScorer();
  return hw::inspectDataset(ds, options);
}

std::string inspectionText(const hw::DatasetInspection& in, const std::string& dataset) {
  std::string out;
  appendFormat(out, "dataset %s (%s layout), robot radio %u%s\n", dataset.c_str(), layoutName(in.format).c_str(),
               in.robot_radio, in.robot_radio_given ? " (robot.txt)" : "");
  appendFormat(out, "duration %s s (%s to %s s)\n\n", num(in.duration_s, "%.1f").c_str(), num(in.first_s, "%.3f").c_str(),
               num(in.last_s, "%.3f").c_str());

  out += "stream          rows      from [s]        to [s]  rate [Hz]  step [s]  out of order  repeated  gaps  longest [s]\n";
  const std::pair<const char*, const hw::StreamSummary*> streams[] = {
      {"odometry", &in.odometry}, {"robot ranges", &in.robot_ranges}, {"beacon ranges", &in.beacon_ranges},
      {"ground truth", &in.truth}};
  for (const auto& [name, s] : streams) {
    out += cell(name, 14, false) + cell(std::to_string(s->rows), 6) + cell(num(s->first_s, "%.3f"), 14) +
           cell(num(s->last_s, "%.3f"), 14) + cell(num(s->rate_hz, "%.2f"), 11) + cell(num(s->median_step_s, "%.3f"), 10) +
           cell(timeOrder(s->order), 14) + cell(std::to_string(s->repeated_stamps), 10) +
           cell(std::to_string(s->gaps.size()), 6) + cell(num(s->longestGap(), "%.1f"), 13) + "\n";
  }

  out += "\nbeacon  TL.txt      x [m]      y [m]  ranges      from [s]        to [s]  min [m]  max [m]  longest pause [s]\n";
  for (const hw::BeaconSummary& b : in.beacons) {
    out += cell(std::to_string(b.id), 6, false) + cell(b.surveyed ? "yes" : "no", 8) + cell(num(b.x, "%.3f"), 11) +
           cell(num(b.y, "%.3f"), 11) + cell(std::to_string(b.ranges), 8) + cell(num(b.first_s, "%.3f"), 14) +
           cell(num(b.last_s, "%.3f"), 14) + cell(num(b.min_m, "%.2f"), 9) + cell(num(b.max_m, "%.2f"), 9) +
           cell(num(b.longest_pause_s, "%.1f"), 19) + "\n";
  }

  if (in.range_error.ranges > 0) {
    out += "\nrange error against the truth: measured - true, and the correction true = scale x measured + offset\n";
    out += cell("", 14, false) + cell("ranges", 7) + cell("mean [m]", 11) + cell("std [m]", 9) + cell("scale", 10) +
           cell("offset [m]", 12) + cell("sigma [m]", 11) + cell("outliers", 10) + "\n";
    const auto errorRow = [](const std::string& name, const hw::RangeError& e) {
      return cell(name, 14, false) + cell(std::to_string(e.ranges), 7) + cell(num(e.bias_m, "%+.3f"), 11) +
             cell(num(e.std_m, "%.3f"), 9) + cell(num(e.scale, "%.4f"), 10) + cell(num(e.offset_m, "%+.3f"), 12) +
             cell(num(e.residual_sigma_m, "%.3f"), 11) + cell(std::to_string(e.outliers), 10) + "\n";
    };
    for (const hw::BeaconSummary& b : in.beacons) {
      if (b.error.ranges > 0) out += errorRow("beacon " + std::to_string(b.id), b.error);
    }
    out += errorRow("all", in.range_error);
  }

  std::size_t warnings = 0;
  for (const hw::Finding& f : in.findings) warnings += f.severity == hw::Severity::kWarning ? 1 : 0;
  appendFormat(out, "\nfindings: %zu warning%s, %zu note%s\n", warnings, warnings == 1 ? "" : "s",
               in.findings.size() - warnings, in.findings.size() - warnings == 1 ? "" : "s");
  for (const hw::Finding& f : in.findings) {
    out += cell(hw::toString(f.severity), 9, false) + f.text + "\n";
    if (!f.hint.empty()) out += "         hint: " + f.hint + "\n";
  }
  return out;
}

eval::Json inspectionJson(const hw::DatasetInspection& in, const std::string& dataset) {
  eval::Json j = eval::Json::object();
  j["dataset"] = dataset;
  j["format"] = in.format;
  j["robot_radio"] = static_cast<long>(in.robot_radio);
  j["robot_radio_given"] = in.robot_radio_given;
  j["first_s"] = in.first_s;
  j["last_s"] = in.last_s;
  j["duration_s"] = in.duration_s;
  eval::Json& streams = j["streams"];
  streams["odometry"] = streamJson(in.odometry);
  streams["robot_ranges"] = streamJson(in.robot_ranges);
  streams["beacon_ranges"] = streamJson(in.beacon_ranges);
  streams["ground_truth"] = streamJson(in.truth);
  j["range_file_order"] = orderJson(in.range_file_order);
  j["range_copies"] = in.range_copies;
  {
    const hw::StandStill& s = in.stand_still;
    eval::Json& st = j["stand_still"];
    st["periods"] = s.periods;
    st["total_s"] = s.total_s;
    st["longest_s"] = s.longest_s;
    st["longest_from_s"] = s.longest_from_s;
    st["still_steps"] = s.still_steps;
    st["still_time_s"] = s.still_time_s;
    st["turn_rate_radps"] = s.turn_rate_radps;
    st["turn_rate_se_radps"] = s.turn_rate_se_radps;
  }
  {
    const hw::OdometrySpikes& s = in.odometry_spikes;
    eval::Json& sp = j["odometry_spikes"];
    sp["count"] = s.count;
    sp["total_m"] = s.total_m;
    sp["largest_m"] = s.largest_m;
    sp["largest_at_s"] = s.largest_at_s;
  }
  eval::Json beacons = eval::Json::array();
  for (const hw::BeaconSummary& b : in.beacons) {
    eval::Json e = eval::Json::object();
    e["id"] = static_cast<long>(b.id);
    e["surveyed"] = b.surveyed;
    e["x_m"] = b.x;
    e["y_m"] = b.y;
    e["ranges"] = b.ranges;
    e["first_s"] = b.first_s;
    e["last_s"] = b.last_s;
    e["min_m"] = b.min_m;
    e["max_m"] = b.max_m;
    e["longest_pause_s"] = b.longest_pause_s;
    e["range_error"] = rangeErrorJson(b.error, true);
    beacons.push(std::move(e));
  }
  j["beacons"] = std::move(beacons);
  {
    eval::Json& ids = j["ids"];
    ids["robot_in_survey"] = in.robot_in_survey;
    if (in.collision_renamed_to != 0) {
      ids["collision_renamed_to"] = static_cast<double>(in.collision_renamed_to);
    } else {
      ids["collision_renamed_to"] = eval::Json();
    }
    ids["self_ranges"] = in.self_ranges;
    eval::Json unknown = eval::Json::object();
    for (const auto& [id, n] : in.unknown_ids) unknown[std::to_string(id)] = n;
    ids["unknown"] = std::move(unknown);
    ids["beacon_ranges_unknown"] = in.beacon_ranges_unknown;
  }
  {
    eval::Json& t = j["truth"];
    t["present"] = in.has_truth;
    t["has_heading"] = in.truth_has_heading;
    t["path_m"] = in.truth_path_m;
    t["ranges_without_truth"] = in.ranges_without_truth;
  }
  j["range_error"] = rangeErrorJson(in.range_error, false);
  {
    const hw::HeadingCheck& h = in.heading;
    eval::Json& e = j["heading"];
    e["stretches"] = h.stretches;
    e["mean_diff_rad"] = h.mean_diff_rad;
    e["mean_diff_se_rad"] = h.mean_diff_se_rad;
    e["circular_std_rad"] = h.circular_std_rad;
    e["share_opposite"] = h.share_opposite;
  }
  {
    const hw::OdometryCheck& o = in.odometry_check;
    eval::Json& e = j["odometry"];
    e["steps"] = o.steps;
    e["duration_s"] = o.steps > 0 ? eval::Json(o.duration_s) : eval::Json();
    e["turn_rate_bias_radps"] = o.turn_rate_bias_radps;
    e["turn_rate_bias_se_radps"] = o.turn_rate_bias_se_radps;
    e["max_turn_diff_rad"] = o.max_turn_diff_rad;
    e["heading_is_odometry"] = std::isfinite(o.turn_rate_bias_radps) ? eval::Json(o.heading_is_odometry) : eval::Json();
    e["stretches"] = o.stretches;
    e["truth_distance_m"] = o.stretches > 0 ? eval::Json(o.truth_distance_m) : eval::Json();
    e["odometry_distance_m"] = o.stretches > 0 ? eval::Json(o.odometry_distance_m) : eval::Json();
    e["distance_scale"] = o.distance_scale;
    e["distance_scale_se"] = o.distance_scale_se;
  }
  {
    const hw::PathErrors& d = in.dead_reckoning;
    eval::Json& e = j["dead_reckoning"];
    e["pairs"] = d.pairs;
    e["ate_rmse_m"] = d.ate_rmse_m;
    e["ate_rmse_aligned_m"] = d.ate_rmse_aligned_m;
    e["final_error_m"] = d.final_error_m;
  }
  eval::Json findings = eval::Json::array();
  for (const hw::Finding& f : in.findings) {
    eval::Json e = eval::Json::object();
    e["severity"] = hw::toString(f.severity);
    e["topic"] = f.topic;
    e["text"] = f.text;
    e["hint"] = f.hint.empty() ? eval::Json() : eval::Json(f.hint);
    findings.push(std::move(e));
  }
  j["findings"] = std::move(findings);
  return j;
}

int inspectCommand(const std::vector<std::string>& argv) {
  hw::Dataset ds;
  std::string dataset;
  std::optional<fs::path> json_file;
  try {
    const Args a("inspect", argv, {{"--help"}, {"--json"}, {}});
    if (a.flag("--help")) {
      std::fputs(kInspectHelp, stdout);
      return 0;
    }
    if (a.positional().size() != 1) throw UsageError("expected one dataset folder\n\n" + std::string(kInspectHelp));
    if (const auto v = a.value("--json")) {
      if (v->empty()) throw UsageError("--json needs a file name");
      json_file = fs::path(*v);
      std::error_code ec;
      if (fs::is_directory(*json_file, ec)) throw UsageError("--json " + *v + ": is a directory, not a file");
      const fs::path parent = json_file->parent_path();
      if (!parent.empty() && !fs::is_directory(parent, ec))
        throw UsageError("--json " + *v + ": no folder " + parent.string() + " to write it in");
    }
    dataset = a.positional()[0];
    ds = hw::readDataset(dataset);  // its errors are the ones rolab replay reports
  } catch (const std::exception& e) {  // usage and dataset errors (file:line:col: message)
    return reportFailure("inspect", e, 2);
  }

  const hw::DatasetInspection in = inspectWithEval(ds);
  if (json_file) {
    try {
      writeFileAtomic(*json_file, inspectionJson(in, dataset).dump() + "\n");
    } catch (const std::exception& e) {
      std::error_code ec;
      fs::remove(json_file->string() + ".tmp", ec);  // nothing half-written
      return reportFailure("inspect", e, 1);
    }
  }
  std::fputs(inspectionText(in, dataset).c_str(), stdout);
  return 0;
}

}  // namespace rolab::tools
