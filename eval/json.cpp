#include "eval/json.h"

#include <cmath>
#include <cstdio>

namespace rolab::eval {

Json Json::object() {
  Json j;
  j.v_ = Object{};
  return j;
}
Json Json::array() {
  Json j;
  j.v_ = Array{};
  return j;
}

bool Json::isObject() const { return std::holds_alternative<Object>(v_); }

Json& Json::operator[](const std::string& key) {
  if (!isObject()) v_ = Object{};
  auto& members = std::get<Object>(v_);
  for (auto& [k, v] : members)
    if (k == key) return v;
  members.emplace_back(key, Json());
  return members.back().second;
}

Json& Json::push(Json v) {
  if (!std::holds_alternative<Array>(v_)) v_ = Array{};
  auto& items = std::get<Array>(v_);
  items.push_back(std::move(v));
  return items.back();
}

static void escapeTo(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
}

void Json::dumpTo(std::string& out, int indent, int depth) const {
  const std::string pad(static_cast<std::size_t>(indent * (depth + 1)), ' ');
  const std::string pad_close(static_cast<std::size_t>(indent * depth), ' ');
  const char* nl = indent > 0 ? "\n" : "";
  if (std::holds_alternative<std::nullptr_t>(v_)) {
    out += "null";
  } else if (auto* b = std::get_if<bool>(&v_)) {
    out += *b ? "true" : "false";
  } else if (auto* d = std::get_if<double>(&v_)) {
    if (!std::isfinite(*d)) {
      out += "null";
    } else if (*d == std::floor(*d) && std::abs(*d) < 1e15) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.0f", *d);
      out += buf;
    } else {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.17g", *d);
      out += buf;
    }
  } else if (auto* s = std::get_if<std::string>(&v_)) {
    escapeTo(out, *s);
  } else if (auto* o = std::get_if<Object>(&v_)) {
    const auto& m = *o;
    if (m.empty()) {
      out += "{}";
      return;
    }
    out += '{';
    out += nl;
    for (std::size_t i = 0; i < m.size(); ++i) {
      out += pad;
      escapeTo(out, m[i].first);
      out += indent > 0 ? ": " : ":";
      m[i].second.dumpTo(out, indent, depth + 1);
      if (i + 1 < m.size()) out += ',';
      out += nl;
    }
    out += pad_close + '}';
  } else if (auto* a = std::get_if<Array>(&v_)) {
    const auto& items = *a;
    if (items.empty()) {
      out += "[]";
      return;
    }
    out += '[';
    out += nl;
    for (std::size_t i = 0; i < items.size(); ++i) {
      out += pad;
      items[i].dumpTo(out, indent, depth + 1);
      if (i + 1 < items.size()) out += ',';
      out += nl;
    }
    out += pad_close + ']';
  }
}

std::string Json::dump(int indent) const {
  std::string out;
  dumpTo(out, indent, 0);
  out += '\n';
  return out;
}

}  // namespace rolab::eval
