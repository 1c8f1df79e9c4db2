#include "scenarios/detail/document.h"

#include <yaml-cpp/eventhandler.h>

#include <sstream>
#include <vector>

namespace rolab::scenarios::detail {
namespace {

// Records where each document starts; YAML::Load builds the tree afterwards. Parsing twice costs
// nothing at scenario sizes and keeps us off yaml-cpp's internal node builder.
class DocumentStarts : public YAML::EventHandler {
 public:
  const std::vector<YAML::Mark>& starts() const { return starts_; }

  void OnDocumentStart(const YAML::Mark& mark) override { starts_.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}

 private:
  std::vector<YAML::Mark> starts_;
};

}  // namespace

YAML::Node loadOneDocument(const std::string& text) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  DocumentStarts handler;
  // Three documents tell apart "one", "more than one" and "stuck": a parser that cannot consume a
  // token reports an empty document starting at that same token on every call, forever.
  constexpr int kEnough = 3;
  for (int i = 0; i < kEnough && parser.HandleNextDocument(handler); ++i) {
    const std::vector<YAML::Mark>& starts = handler.starts();
    if (starts.size() >= 2 && starts.back().pos == starts[starts.size() - 2].pos) {
      const auto pos = static_cast<std::size_t>(starts.back().pos);
      throw YAML::ParserException(starts.back(),
                                  pos < text.size() ? "unexpected '" + text.substr(pos, 1) + "'" : "unexpected end");
    }
  }
  if (handler.starts().size() > 1) {
    throw YAML::ParserException(handler.starts()[1], "expected one YAML document; a second one starts here");
  }
  return YAML::Load(text);
}

}  // namespace rolab::scenarios::detail
