#include "eval/json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

const std::string& Json::text() const {
  static const std::string kEmpty;
  const std::string* s = std::get_if<std::string>(&v_);
  return s != nullptr ? *s : kEmpty;
}

const Json::Array& Json::items() const {
  static const Array kEmpty;
  const Array* a = std::get_if<Array>(&v_);
  return a != nullptr ? *a : kEmpty;
}

const Json::Object& Json::members() const {
  static const Object kEmpty;
  const Object* o = std::get_if<Object>(&v_);
  return o != nullptr ? *o : kEmpty;
}

// A recursive-descent reader; fail() turns the offset into line:column for the message.
class Json::Parser {
 public:
  Parser(const std::string& text, const std::string& where) : s_(text), where_(where) {}
  Json parse() {
    Json v = value(0);
    skip();
    if (i_ != s_.size()) fail("unexpected text after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    int line = 1, col = 1;
    for (std::size_t k = 0; k < i_ && k < s_.size(); ++k) {
      if (s_[k] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw std::runtime_error(where_ + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + what);
  }
  void skip() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r')) ++i_;
  }
  bool eat(const char* word) {
    const std::size_t n = std::strlen(word);
    if (s_.compare(i_, n, word) != 0) return false;
    i_ += n;
    return true;
  }
  bool at(char c) const { return i_ < s_.size() && s_[i_] == c; }
  void appendUtf8(std::string& out, unsigned code) {
    if (code < 0x80) {
      out += static_cast<char>(code);
    } else if (code < 0x800) {
      out += static_cast<char>(0xC0 | (code >> 6));
      out += static_cast<char>(0x80 | (code & 0x3F));
    } else {
      out += static_cast<char>(0xE0 | (code >> 12));
      out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (code & 0x3F));
    }
  }
  std::string str() {
    ++i_;  // opening quote
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      const char c = s_[i_++];
      if (c != '\\') {
        out += c;
        continue;
      }
      if (i_ >= s_.size()) fail("unterminated string");
      const char e = s_[i_++];
      switch (e) {
        case 'n': out += '\n'; break;
        case 't': out += '\t'; break;
        case 'r': out += '\r'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'u': {
          if (i_ + 4 > s_.size()) fail("bad \\u escape");
          const std::string hex = s_.substr(i_, 4);
          char* end = nullptr;
          const unsigned long code = std::strtoul(hex.c_str(), &end, 16);
          if (end != hex.c_str() + 4) fail("bad \\u escape");
          i_ += 4;
          appendUtf8(out, static_cast<unsigned>(code));
          break;
        }
        default: out += e;
      }
    }
    if (i_ >= s_.size()) fail("unterminated string");
    ++i_;
    return out;
  }
  /// The elements of an object or array up to `close`, each read by each(); at the opening bracket.
  template <class Each>
  void elements(char close, Each each) {
    ++i_;
    skip();
    if (at(close)) {
      ++i_;
      return;
    }
    for (;;) {
      each();
      skip();
      if (at(',')) {
        ++i_;
      } else if (at(close)) {
        ++i_;
        return;
      } else {
        fail(std::string("expected ',' or '") + close + "'");
      }
    }
  }
  Json object(int depth) {
    Json out = Json::object();
    Object& o = std::get<Object>(out.v_);
    elements('}', [&] {
      skip();
      if (!at('"')) fail("expected a key in quotes");
      std::string key = str();
      skip();
      if (!at(':')) fail("expected ':'");
      ++i_;
      o.emplace_back(std::move(key), value(depth + 1));
    });
    return out;
  }
  Json array(int depth) {
    Json out = Json::array();
    Array& a = std::get<Array>(out.v_);
    elements(']', [&] { a.push_back(value(depth + 1)); });
    return out;
  }
  Json value(int depth) {
    if (depth > 64) fail("nested too deeply");
    skip();
    if (i_ >= s_.size()) fail("unexpected end of the file");
    if (at('{')) return object(depth);
    if (at('[')) return array(depth);
    if (at('"')) return Json(str());
    if (eat("true")) return Json(true);
    if (eat("false")) return Json(false);
    if (eat("null")) return Json();
    const char* begin = s_.c_str() + i_;
    char* end = nullptr;
    const double d = std::strtod(begin, &end);
    if (end == begin) fail("expected a JSON value");
    i_ += static_cast<std::size_t>(end - begin);
    return Json(d);
  }

  const std::string& s_;
  const std::string& where_;
  std::size_t i_ = 0;
};

Json Json::parse(const std::string& text, const std::string& where) { return Parser(text, where).parse(); }

Json Json::parseFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path.string());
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
