#pragma once
/// @file report.h
/// @brief report.html: one self-contained HTML page per run folder (`rolab run`, `rolab replay`),
/// per study folder (`rolab study`, `rolab merge`) and per `rolab compare` folder.
///
/// Contract of every report:
///  - self-contained: plots (plots/*.png) and the video (video.mp4) are embedded as data: URIs; no
///    network, no other file is referenced — except a video larger than kEmbedLimitBytes, which is
///    linked by its relative name ("video.mp4") and the page says so. A Content-Security-Policy
///    meta tag allows nothing but inline styles/scripts and data: images/media (plus 'self' media
///    when a video is linked), so a reference that slipped in fails loudly in a browser.
///  - the metrics: every scalar of metrics.json (summary.json for a study), nested objects
///    flattened with dotted keys ("details.range_sigma_m"); arrays of scalars joined by ", ".
///    Each cell carries data-col (estimator, or "variation / estimator"), data-key and data-value
///    (the JSON text of the value, 17 significant digits, "null" for null) beside the shown text
///    (6 significant digits; a null is "-"), so a test can check the table against the JSON.
///  - the diagnostics first, in a box of their own (metrics.json "diagnostics"; a study's failed runs).
///  - the resolved options: scenario.yaml or replay.json, and the config/ copies.
///  - deterministic for the same folder content: no time stamps, no absolute paths of its own.
///  - with the URL fragment "#selftest" an inline script writes what a browser test needs into
///    <pre id="selftest">: the page's errors (script errors, failed loads, console.error/warn) and
///    the video's duration, readyState and size once it has loaded (tests/tools/test_report_chromium.py).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "eval/json.h"

namespace rolab::tools {

/// A video above this size is linked instead of embedded (a data: URI of 50 MB is 67 MB of text).
/// The environment variable ROLAB_REPORT_EMBED_LIMIT_BYTES (a whole number) replaces it, for tests.
inline constexpr std::uintmax_t kEmbedLimitBytes = 50ull * 1024 * 1024;

/// What a run folder's own files do not hold but its report should show.
struct RunReportExtras {
  std::string inspection_text;  ///< `rolab inspect`'s report of the replayed dataset, or empty
  eval::Json inspection_json;   ///< the same as `rolab inspect --json` writes (null when not given)
};

/// The report of the run folder `dir` (metrics.json must exist; every other file is optional).
/// `title` names the run (the final folder's name: `dir` may be the staging folder). Throws
/// std::runtime_error when metrics.json cannot be read.
std::string runReportHtml(const std::filesystem::path& dir, const std::string& title, const RunReportExtras& extras = {});
/// Writes runReportHtml into dir/report.html (atomically).
void writeRunReport(const std::filesystem::path& dir, const std::string& title, const RunReportExtras& extras = {});

/// The report of the study folder `dir` (summary.json and study.json; plots/*.png when drawn).
std::string studyReportHtml(const std::filesystem::path& dir, const std::string& title);
void writeStudyReport(const std::filesystem::path& dir, const std::string& title);

/// Several run folders side by side: one column group per run in the metrics tables, each plot
/// name as a row with the runs' plots beside each other, the videos and options likewise.
/// `names` label the runs (same length as `dirs`); `out_dir` is the folder the report will be in
/// (a video too big to embed is linked relative to it).
std::string compareReportHtml(const std::vector<std::filesystem::path>& dirs, const std::vector<std::string>& names,
                              const std::filesystem::path& out_dir);

/// Standard base64 (RFC 4648, with padding) of `bytes`.
std::string base64(const std::string& bytes);
/// `text` with & < > " ' replaced by their HTML entities.
std::string htmlEscape(const std::string& text);

}  // namespace rolab::tools
