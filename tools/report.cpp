#include "tools/report.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "core/format.h"
#include "tools/pipeline.h"
#include "tools/results_table.h"

namespace rolab::tools {

namespace fs = std::filesystem;
using eval::Json;

std::string base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  const auto byte = [&bytes](std::size_t k) { return static_cast<unsigned>(static_cast<unsigned char>(bytes[k])); };
  for (; i + 3 <= bytes.size(); i += 3) {
    const unsigned v = byte(i) << 16 | byte(i + 1) << 8 | byte(i + 2);
    out += kAlphabet[v >> 18 & 63];
    out += kAlphabet[v >> 12 & 63];
    out += kAlphabet[v >> 6 & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    const unsigned v = byte(i) << 16 | (rest == 2 ? byte(i + 1) << 8 : 0u);
    out += kAlphabet[v >> 18 & 63];
    out += kAlphabet[v >> 12 & 63];
    out += rest == 2 ? kAlphabet[v >> 6 & 63] : '=';
    out += '=';
  }
  return out;
}

std::string htmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

std::optional<std::string> readFile(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return std::nullopt;
  std::ifstream in(p, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Json readJson(const fs::path& p) {
  if (!fs::is_regular_file(p)) throw std::runtime_error(p.string() + ": no such file");
  return Json::parseFile(p);
}

// ---------------------------------------------------------------------------------------------
// Page frame: the style, the Content-Security-Policy and the self-test hooks.

const char* kStyle = R"(
body{font:14px/1.45 system-ui,sans-serif;margin:1.5em auto;max-width:1400px;padding:0 1em;color:#222}
h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ccc}
.sub{color:#555;margin-top:0}
.diagnostics{border:2px solid #c60;background:#fff4e5;padding:.6em 1em;border-radius:4px}
.diagnostics.none{border-color:#4a4;background:#eefbea}
.diagnostics li{margin:.2em 0}
table{border-collapse:collapse;margin:.5em 0}
th,td{border:1px solid #ccc;padding:2px 8px;vertical-align:top}
td{max-width:36em;overflow-wrap:anywhere}
th{background:#f3f3f3;text-align:left}
td.num{text-align:right;font-family:ui-monospace,monospace}
td.null{text-align:center;color:#888}
td.key{font-family:ui-monospace,monospace;white-space:nowrap}
pre{background:#f7f7f7;border:1px solid #ddd;padding:.5em;overflow:auto;max-height:40em;font-size:12px}
figure{margin:.5em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:12px;color:#555}
.side{display:grid;gap:1em}
.side>div{min-width:0}
video{max-width:100%;background:#000}
.note{color:#555;font-style:italic}
)";

// Installed first, so that errors of anything after it are seen (capture phase: a failed <img> or
// <video> load does not bubble). Harmless without #selftest: it only records.
const char* kSelftestHead = R"(
window.rolabErrors = [];
window.addEventListener('error', function (e) {
  var t = e.target;
  if (t && t !== window && t.tagName) {
    window.rolabErrors.push('failed to load <' + t.tagName.toLowerCase() + '> ' + String(t.currentSrc || t.src || '').slice(0, 60));
  } else {
    window.rolabErrors.push('script error: ' + String(e.message));
  }
}, true);
window.addEventListener('unhandledrejection', function (e) { window.rolabErrors.push('unhandled rejection: ' + String(e.reason)); });
['error', 'warn'].forEach(function (level) {
  var original = console[level];
  console[level] = function () {
    window.rolabErrors.push('console.' + level + ': ' + Array.prototype.join.call(arguments, ' '));
    return original.apply(console, arguments);
  };
});
)";

// With #selftest: <pre id="selftest"> gets {"errors": [...], "videos": [{id, state, duration, ...}]},
// rewritten whenever something changes; data-done="yes" once every video has loaded or failed.
const char* kSelftestTail = R"(
(function () {
  if (location.hash !== '#selftest') return;
  var out = document.getElementById('selftest');
  var videos = Array.prototype.slice.call(document.querySelectorAll('video'));
  var result = {errors: window.rolabErrors, videos: []};
  var pending = videos.length;
  function write() {
    out.textContent = JSON.stringify(result);
    out.setAttribute('data-done', pending === 0 ? 'yes' : 'no');
  }
  videos.forEach(function (v) {
    var r = {id: v.id, state: 'pending'};
    result.videos.push(r);
    function done(state) {
      if (r.state !== 'pending') return;
      r.state = state;
      r.duration = v.duration;
      r.readyState = v.readyState;
      r.width = v.videoWidth;
      r.height = v.videoHeight;
      r.error = v.error ? v.error.code : null;
      pending -= 1;
      write();
    }
    v.addEventListener('loadeddata', function () { done('loaded'); });
    v.addEventListener('error', function () { done('error'); });
    if (v.readyState >= 2) done('loaded');
  });
  window.addEventListener('load', write);
  setInterval(write, 200);
  write();
})();
)";

std::string pageHead(const std::string& title, bool linked_media) {
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  // Nothing may be fetched: inline style and script, data: images and media; a linked (too big)
  // video is the one exception, a file beside the report.
  h += "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; media-src data:";
  if (linked_media) h += " 'self'";
  h += "; style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += "<title>" + htmlEscape(title) + "</title>\n<style>" + std::string(kStyle) + "</style>\n";
  h += "<script>" + std::string(kSelftestHead) + "</script>\n</head>\n<body>\n";
  return h;
}

std::string pageTail() {
  return "<pre id=\"selftest\" hidden></pre>\n<script>" + std::string(kSelftestTail) + "</script>\n</body>\n</html>\n";
}

// ---------------------------------------------------------------------------------------------
// Values and tables.

bool isScalar(const Json& j) { return !j.isObject() && !j.isArray(); }

/// The JSON text of `j` on one line (Json::dump ends in a newline).
std::string jsonText(const Json& j) {
  std::string s = j.dump(0);
  while (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

/// The scalar leaves of `j` with dotted keys, in file order. Arrays of scalars are leaves; arrays
/// holding objects (per-run lists, diagnostics of objects) are left out, as are keys in `skip`
/// (top level only).
void flatten(const Json& j, const std::string& prefix, const std::set<std::string>& skip,
             std::vector<std::pair<std::string, const Json*>>& out) {
  for (const auto& [k, v] : j.members()) {
    if (prefix.empty() && skip.count(k) != 0) continue;
    const std::string key = prefix.empty() ? k : prefix + "." + k;
    if (v.isObject()) {
      flatten(v, key, skip, out);
    } else if (v.isArray()) {
      if (std::all_of(v.items().begin(), v.items().end(), isScalar)) out.emplace_back(key, &v);
    } else {
      out.emplace_back(key, &v);
    }
  }
}

std::string shownScalar(const Json& v) {
  if (v.isNull()) return "-";
  if (v.isBool()) return v.boolean() ? "true" : "false";
  if (v.isString()) return v.text();
  const double d = v.number();
  if (!std::isfinite(d)) return "-";
  std::string s;
  if (d == std::floor(d) && std::abs(d) < 1e15)
    appendFormat(s, "%.0f", d);
  else
    appendFormat(s, "%.6g", d);
  return s;
}

/// One <td> of a metrics table: the shown text and, for a test, the exact JSON value.
std::string valueCell(const Json* v, const std::string& run, const std::string& col, const std::string& key) {
  std::string attrs;
  if (!run.empty()) attrs += " data-run=\"" + htmlEscape(run) + "\"";
  attrs += " data-col=\"" + htmlEscape(col) + "\" data-key=\"" + htmlEscape(key) + "\"";
  if (v == nullptr) return "<td class=\"null\"" + attrs + "></td>";
  std::string shown, exact;
  const char* cls = "";
  if (v->isArray()) {
    for (const Json& e : v->items()) shown += (shown.empty() ? "" : ", ") + shownScalar(e);
    exact = jsonText(*v);
  } else {
    shown = shownScalar(*v);
    exact = v->isString() ? v->text() : jsonText(*v);
    if (v->isNull() || (v->isNumber() && !std::isfinite(v->number())))
      cls = " class=\"null\"";
    else if (v->isNumber())
      cls = " class=\"num\"";
  }
  return "<td" + std::string(cls) + attrs + " data-value=\"" + htmlEscape(exact) + "\">" + htmlEscape(shown) + "</td>";
}

/// A table of column groups: groups[g] = (group name or "" for none, columns of (name, object)).
/// Rows: the union of the columns' flattened keys in first-seen order.
struct Column {
  std::string name;
  const Json* object;
};
struct Group {
  std::string name;
  std::vector<Column> columns;
};

std::string metricsTable(const std::string& id, const std::vector<Group>& groups, const std::set<std::string>& skip,
                         const std::string& corner) {
  std::vector<std::string> keys;
  std::set<std::string> seen;
  std::vector<std::vector<std::map<std::string, const Json*>>> cells(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (const Column& c : groups[g].columns) {
      std::vector<std::pair<std::string, const Json*>> flat;
      if (c.object != nullptr) flatten(*c.object, "", skip, flat);
      std::map<std::string, const Json*> m;
      for (const auto& [k, v] : flat) {
        m.emplace(k, v);
        if (seen.insert(k).second) keys.push_back(k);
      }
      cells[g].push_back(std::move(m));
    }
  }
  const bool grouped = std::any_of(groups.begin(), groups.end(), [](const Group& g) { return !g.name.empty(); });
  std::string t = "<table id=\"" + id + "\">\n<thead>\n";
  if (grouped) {
    t += "<tr><th></th>";
    for (const Group& g : groups) {
      t += "<th colspan=\"" + std::to_string(std::max<std::size_t>(1, g.columns.size())) + "\">" + htmlEscape(g.name) + "</th>";
    }
    t += "</tr>\n";
  }
  t += "<tr><th>" + htmlEscape(corner) + "</th>";
  for (const Group& g : groups) {
    for (const Column& c : g.columns) t += "<th>" + htmlEscape(c.name) + "</th>";
    if (g.columns.empty()) t += "<th></th>";
  }
  t += "</tr>\n</thead>\n<tbody>\n";
  for (const std::string& k : keys) {
    t += "<tr><td class=\"key\">" + htmlEscape(k) + "</td>";
    for (std::size_t g = 0; g < groups.size(); ++g) {
      for (std::size_t c = 0; c < groups[g].columns.size(); ++c) {
        const auto it = cells[g][c].find(k);
        t += valueCell(it == cells[g][c].end() ? nullptr : it->second, groups[g].name, groups[g].columns[c].name, k);
      }
      if (groups[g].columns.empty()) t += "<td></td>";
    }
    t += "</tr>\n";
  }
  t += "</tbody>\n</table>\n";
  return t;
}

std::string diagnosticsBox(const std::vector<std::string>& lines, const std::string& none) {
  if (lines.empty()) return "<div id=\"diagnostics\" class=\"diagnostics none\">" + htmlEscape(none) + "</div>\n";
  std::string s = "<div id=\"diagnostics\" class=\"diagnostics\"><strong>" + std::to_string(lines.size()) +
                  (lines.size() == 1 ? " diagnostic" : " diagnostics") + "</strong>\n<ul>\n";
  for (const auto& l : lines) s += "<li>" + htmlEscape(l) + "</li>\n";
  return s + "</ul></div>\n";
}

std::vector<std::string> stringsOf(const Json* list) {
  std::vector<std::string> out;
  if (list == nullptr) return out;
  for (const Json& e : list->items()) out.push_back(e.isString() ? e.text() : jsonText(e));
  return out;
}

// ---------------------------------------------------------------------------------------------
// Files of a folder: plots, video, options.

std::uintmax_t embedLimitBytes() {
  if (const char* env = std::getenv("ROLAB_REPORT_EMBED_LIMIT_BYTES")) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(env, &end, 10);
    if (end != env && *end == '\0') return v;
  }
  return kEmbedLimitBytes;
}

std::vector<fs::path> plotsOf(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir / "plots", ec)) return out;
  for (const auto& e : fs::directory_iterator(dir / "plots", ec)) {
    if (e.path().extension() == ".png") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string figure(const fs::path& png, const std::string& caption) {
  const auto bytes = readFile(png);
  if (!bytes) return "<p class=\"note\">" + htmlEscape(caption) + ": unreadable</p>\n";
  return "<figure><img alt=\"" + htmlEscape(caption) + "\" src=\"data:image/png;base64," + base64(*bytes) +
         "\"><figcaption>" + htmlEscape(caption) + "</figcaption></figure>\n";
}

/// The <video> of dir/video.mp4 (empty when there is none); `linked` is set when it is too big to embed.
/// `href` is the file's name as seen from the report.
std::string videoElement(const fs::path& dir, const std::string& id, const std::string& href, bool* linked) {
  const fs::path p = dir / "video.mp4";
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) return {};
  const std::uintmax_t size = fs::file_size(p, ec);
  const std::uintmax_t limit = embedLimitBytes();
  std::string s;
  // Muted and without autoplay: a report opened in a browser shows the first frame and waits.
  if (!ec && size > limit) {
    *linked = true;
    char mb[64];
    std::snprintf(mb, sizeof mb, "%.0f MB", static_cast<double>(size) / (1024.0 * 1024.0));
    char lim[64];
    std::snprintf(lim, sizeof lim, "%.0f MB", static_cast<double>(limit) / (1024.0 * 1024.0));
    s += "<p class=\"note\" id=\"video-linked\">The video (" + std::string(mb) + ") is too big to embed (limit " +
         std::string(lim) + "): it is linked as " + htmlEscape(href) + " and plays only beside this report.</p>\n";
    s += "<video id=\"" + id + "\" controls muted preload=\"metadata\" src=\"" + htmlEscape(href) + "\"></video>\n";
    return s;
  }
  const auto bytes = readFile(p);
  if (!bytes) return "<p class=\"note\">video.mp4: unreadable</p>\n";
  s += "<video id=\"" + id + "\" controls muted preload=\"auto\" src=\"data:video/mp4;base64," + base64(*bytes) +
       "\"></video>\n";
  return s;
}

std::string preBlock(const std::string& caption, const std::string& text) {
  return "<h3>" + htmlEscape(caption) + "</h3>\n<pre>" + htmlEscape(text) + "</pre>\n";
}

/// scenario.yaml or replay.json, then config/* in name order.
std::string optionsOf(const fs::path& dir) {
  std::string s;
  for (const char* name : {"scenario.yaml", "replay.json"}) {
    if (const auto text = readFile(dir / name)) s += preBlock(name, *text);
  }
  std::error_code ec;
  if (fs::is_directory(dir / "config", ec)) {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir / "config", ec)) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      if (const auto text = readFile(f)) s += preBlock("config/" + f.filename().string(), *text);
    }
  }
  if (s.empty()) s = "<p class=\"note\">No scenario.yaml or replay.json in the folder.</p>\n";
  return s;
}

/// The "what was run" line under the title, from metrics.json's source.
std::string sourceLine(const Json& metrics) {
  const Json* src = metrics.find("source");
  if (src == nullptr) return {};
  std::string s;
  const std::string kind = src->text("kind");
  if (kind == "simulation") {
    s = "simulation of " + src->text("scenario") + ", seed " + src->text("seed");
  } else if (kind == "dataset") {
    s = "replay of the dataset " + src->text("path") + " (" + src->text("format") + " layout)";
  } else {
    s = kind;
  }
  const double frames = src->number("frames");
  if (std::isfinite(frames)) appendFormat(s, ", %.0f frames", frames);
  return s;
}

Group estimatorGroup(const Json& metrics, const std::string& name) {
  Group g{name, {}};
  if (const Json* est = metrics.find("estimators")) {
    for (const auto& [label, m] : est->members()) g.columns.push_back({label, &m});
  }
  return g;
}

}  // namespace

// -------------------------------------------------------------------------------------------------

std::string runReportHtml(const fs::path& dir, const std::string& title, const RunReportExtras& extras) {
  const Json metrics = readJson(dir / "metrics.json");
  bool linked = false;
  const std::string video = videoElement(dir, "video", "video.mp4", &linked);
  std::string h = pageHead("rolab run " + title, linked);
  h += "<h1>" + htmlEscape(title) + "</h1>\n<p class=\"sub\">" + htmlEscape(sourceLine(metrics)) + "</p>\n";
  h += "<h2>Diagnostics</h2>\n" + diagnosticsBox(stringsOf(metrics.find("diagnostics")), "No diagnostics.");

  h += "<h2>Results</h2>\n<pre id=\"results\">" + htmlEscape(resultsTable(metrics)) + "</pre>\n";
  h += "<h2>Metrics (metrics.json)</h2>\n";
  h += "<p class=\"note\">Every estimator's metrics as metrics.json holds them; - marks a number that cannot be "
       "computed (null).</p>\n";
  h += metricsTable("metrics", {estimatorGroup(metrics, "")}, {"diagnostics"}, "metric");
  {
    Json rest = Json::object();
    for (const auto& [k, v] : metrics.members()) {
      if (k != "estimators" && k != "diagnostics") rest[k] = v;
    }
    h += "<h3>Source and outputs</h3>\n";
    h += metricsTable("source", {Group{"", {{"value", &rest}}}}, {}, "key");
  }

  h += "<h2>Plots</h2>\n";
  const std::vector<fs::path> plots = plotsOf(dir);
  if (plots.empty()) h += "<p class=\"note\">No plots in this run folder (--no-plots, or no matplotlib).</p>\n";
  for (const auto& p : plots) h += figure(p, "plots/" + p.filename().string());

  h += "<h2>Video</h2>\n";
  h += video.empty() ? "<p class=\"note\">No video in this run folder.</p>\n" : video;

  if (!extras.inspection_text.empty()) {
    h += "<h2>Dataset inspection (rolab inspect)</h2>\n<pre id=\"inspection\">" + htmlEscape(extras.inspection_text) + "</pre>\n";
    if (!extras.inspection_json.isNull())
      h += "<details><summary>as JSON (rolab inspect --json)</summary><pre>" + htmlEscape(extras.inspection_json.dump()) +
           "</pre></details>\n";
  }
  h += "<h2>Options</h2>\n" + optionsOf(dir);
  h += pageTail();
  return h;
}

void writeRunReport(const fs::path& dir, const std::string& title, const RunReportExtras& extras) {
  writeFileAtomic(dir / "report.html", runReportHtml(dir, title, extras));
}

std::string studyReportHtml(const fs::path& dir, const std::string& title) {
  const Json summary = readJson(dir / "summary.json");
  std::string h = pageHead("rolab study " + title, false);
  const Json* study = summary.find("study");
  std::string sub;
  if (study != nullptr) {
    appendFormat(sub, "study %s of the scenario %s: %.0f runs per variation, seed %s", study->text("name").c_str(),
                 study->text("scenario").c_str(), study->number("runs"), study->text("seed").c_str());
  }
  h += "<h1>" + htmlEscape(title) + "</h1>\n<p class=\"sub\">" + htmlEscape(sub) + "</p>\n";

  // The diagnostics of a study: runs that failed (with their reasons) and runs that diverged.
  std::vector<std::string> diags;
  std::vector<Group> groups;
  Group all{"", {}};
  std::vector<std::string> col_names;
  if (const Json* gs = summary.find("groups")) {
    for (const Json& g : gs->items()) {
      const std::string name = g.text("variation") + " / " + g.text("estimator");
      col_names.push_back(name);
      all.columns.push_back({name, &g});
      if (const Json* failed = g.find("failed_runs")) {
        for (const Json& f : failed->items()) {
          diags.push_back(name + ": run " + shownScalar(f.find("run") ? *f.find("run") : Json()) + " (seed " +
                          f.text("seed") + ") failed: " + f.text("reason"));
        }
      }
      const double diverged = g.number("diverged");
      if (std::isfinite(diverged) && diverged > 0) {
        std::string d;
        appendFormat(d, "%s: %.0f of %.0f finished runs diverged (position error beyond the study's threshold)",
                     name.c_str(), diverged, g.number("finished"));
        diags.push_back(d);
      }
    }
  }
  h += "<h2>Diagnostics</h2>\n" + diagnosticsBox(diags, "No failed or diverged runs.");
  h += "<h2>Summary (summary.json)</h2>\n";
  h += "<p class=\"note\">Per variation and estimator, over its finished runs (tools/study.h says how each number is "
       "computed); - marks a number that cannot be computed (null).</p>\n";
  h += metricsTable("metrics", {all}, {"variation", "estimator", "per_run", "failed_runs"}, "metric");
  if (study != nullptr) {
    h += "<h3>Study</h3>\n";
    h += metricsTable("study", {Group{"", {{"value", study}}}}, {}, "key");
  }

  h += "<h2>Plots</h2>\n";
  const std::vector<fs::path> plots = plotsOf(dir);
  if (plots.empty()) h += "<p class=\"note\">No plots in this study folder (--no-plots, or no matplotlib).</p>\n";
  for (const auto& p : plots) h += figure(p, "plots/" + p.filename().string());

  // Per run, one table per group: a study may hold hundreds of runs, so folded.
  if (const Json* gs = summary.find("groups")) {
    h += "<h2>Runs</h2>\n";
    std::size_t k = 0;
    for (const Json& g : gs->items()) {
      const Json* runs = g.find("per_run");
      const std::string name = k < col_names.size() ? col_names[k] : "";
      ++k;
      if (runs == nullptr || runs->items().empty()) continue;
      Group per{"", {}};
      std::vector<std::string> labels;
      labels.reserve(runs->items().size());
      for (const Json& r : runs->items()) labels.push_back("run " + shownScalar(r.find("run") ? *r.find("run") : Json()));
      for (std::size_t i = 0; i < runs->items().size(); ++i) per.columns.push_back({labels[i], &runs->items()[i]});
      h += "<details><summary>" + htmlEscape(name) + ": " + std::to_string(runs->items().size()) +
           " finished runs</summary>\n" + metricsTable("runs-" + std::to_string(k), {per}, {"run"}, "per run") +
           "</details>\n";
    }
  }
  h += "<h2>Options</h2>\n";
  if (const auto text = readFile(dir / "study.json")) h += preBlock("study.json", *text);
  if (const auto text = readFile(dir / "merged_from.txt")) h += preBlock("merged_from.txt", *text);
  h += pageTail();
  return h;
}

void writeStudyReport(const fs::path& dir, const std::string& title) {
  writeFileAtomic(dir / "report.html", studyReportHtml(dir, title));
}

std::string compareReportHtml(const std::vector<fs::path>& dirs, const std::vector<std::string>& names,
                              const fs::path& out_dir) {
  if (dirs.size() != names.size()) throw std::logic_error("compareReportHtml: one name per folder");
  std::vector<Json> metrics;
  metrics.reserve(dirs.size());
  for (const auto& d : dirs) metrics.push_back(readJson(d / "metrics.json"));

  std::string title = "rolab compare";
  for (const auto& n : names) title += " " + n;
  // A video too big to embed is linked by its path relative to the compare folder.
  std::vector<std::string> videos;
  bool linked = false;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const fs::path rel = fs::absolute(dirs[i] / "video.mp4").lexically_normal().lexically_relative(fs::absolute(out_dir).lexically_normal());
    videos.push_back(videoElement(dirs[i], "video-" + std::to_string(i + 1), rel.string(), &linked));
  }
  std::string h = pageHead(title, linked);
  h += "<h1>" + htmlEscape(title) + "</h1>\n<ul class=\"sub\">\n";
  for (std::size_t i = 0; i < dirs.size(); ++i)
    h += "<li><strong>" + htmlEscape(names[i]) + "</strong>: " + htmlEscape(sourceLine(metrics[i])) + "</li>\n";
  h += "</ul>\n";

  std::vector<std::string> diags;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    for (const auto& d : stringsOf(metrics[i].find("diagnostics"))) diags.push_back(names[i] + ": " + d);
  }
  h += "<h2>Diagnostics</h2>\n" + diagnosticsBox(diags, "No diagnostics in any of the runs.");

  const std::string side = "<div class=\"side\" style=\"grid-template-columns:repeat(" + std::to_string(dirs.size()) +
                           ",minmax(0,1fr))\">\n";
  h += "<h2>Results</h2>\n" + side;
  for (std::size_t i = 0; i < dirs.size(); ++i)
    h += "<div><h3>" + htmlEscape(names[i]) + "</h3><pre>" + htmlEscape(resultsTable(metrics[i])) + "</pre></div>\n";
  h += "</div>\n";

  h += "<h2>Metrics (metrics.json of each run)</h2>\n";
  h += "<p class=\"note\">One column group per run; - marks a number that cannot be computed (null), an empty cell "
       "a metric that run does not have.</p>\n";
  std::vector<Group> groups;
  for (std::size_t i = 0; i < dirs.size(); ++i) groups.push_back(estimatorGroup(metrics[i], names[i]));
  h += metricsTable("metrics", groups, {"diagnostics"}, "metric");
  {
    std::vector<Json> rest(dirs.size(), Json::object());
    std::vector<Group> src;
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      for (const auto& [k, v] : metrics[i].members()) {
        if (k != "estimators" && k != "diagnostics") rest[i][k] = v;
      }
    }
    for (std::size_t i = 0; i < dirs.size(); ++i) src.push_back(Group{names[i], {{"value", &rest[i]}}});
    h += "<h3>Source and outputs</h3>\n" + metricsTable("source", src, {}, "key");
  }

  // Plots: one row per plot name that any run has, the runs' versions side by side.
  h += "<h2>Plots</h2>\n";
  std::vector<std::string> plot_names;
  for (const auto& d : dirs) {
    for (const auto& p : plotsOf(d)) {
      const std::string n = p.filename().string();
      if (std::find(plot_names.begin(), plot_names.end(), n) == plot_names.end()) plot_names.push_back(n);
    }
  }
  std::sort(plot_names.begin(), plot_names.end());
  if (plot_names.empty()) h += "<p class=\"note\">None of the runs has plots.</p>\n";
  for (const auto& n : plot_names) {
    h += "<h3>plots/" + htmlEscape(n) + "</h3>\n" + side;
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      std::error_code ec;
      h += "<div>";
      if (fs::is_regular_file(dirs[i] / "plots" / n, ec))
        h += figure(dirs[i] / "plots" / n, names[i]);
      else
        h += "<p class=\"note\">" + htmlEscape(names[i]) + ": no such plot</p>";
      h += "</div>\n";
    }
    h += "</div>\n";
  }

  h += "<h2>Videos</h2>\n";
  if (std::all_of(videos.begin(), videos.end(), [](const std::string& v) { return v.empty(); })) {
    h += "<p class=\"note\">None of the runs has a video.</p>\n";
  } else {
    h += side;
    for (std::size_t i = 0; i < dirs.size(); ++i)
      h += "<div><h3>" + htmlEscape(names[i]) + "</h3>" + (videos[i].empty() ? "<p class=\"note\">no video</p>" : videos[i]) + "</div>\n";
    h += "</div>\n";
  }

  h += "<h2>Options</h2>\n" + side;
  for (std::size_t i = 0; i < dirs.size(); ++i) h += "<div><h3>" + htmlEscape(names[i]) + "</h3>" + optionsOf(dirs[i]) + "</div>\n";
  h += "</div>\n";
  h += pageTail();
  return h;
}

}  // namespace rolab::tools
