// Graphviz DOT of a compiled graph: passes are boxes (culled ones dashed and grey),
// resource versions are ellipses ("name v1"; imports filled, history double-bordered),
// arrows go from a version to its readers and from a writer to the version it makes.
#include <sstream>

#include "framegraph/graph.h"

namespace bounce::fg {
namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string Graph::graphviz(const CompiledGraph& plan) const {
  std::ostringstream dot;
  dot << "digraph framegraph {\n  rankdir=LR;\n  node [fontname=\"Helvetica\"];\n";
  std::vector<uint32_t> position(passes_.size(), kNone);
  for (uint32_t i = 0; i < plan.passes.size(); ++i) position[plan.passes[i].pass] = i;
  for (uint32_t p = 0; p < passes_.size(); ++p) {
    bool culled = p < plan.culled.size() && plan.culled[p];
    std::string label = passes_[p].name;
    if (!culled) label = "#" + std::to_string(position[p]) + " " + label;
    dot << "  p" << p << " [shape=box, label=" << quoted(label)
        << (culled ? ", style=dashed, color=grey, fontcolor=grey" : ", style=bold") << "];\n";
  }
  for (uint32_t r = 0; r < resources_.size(); ++r) {
    const Resource& res = resources_[r];
    const char* style = res.origin == Origin::Imported  ? ", style=filled, fillcolor=lightgrey"
                        : res.origin == Origin::History ? ", peripheries=2"
                                                        : "";
    for (uint32_t v = 0; v < res.producers.size(); ++v)
      dot << "  r" << r << "_" << v << " [shape=ellipse, label="
          << quoted(res.name + " v" + std::to_string(v)) << style << "];\n";
  }
  for (uint32_t p = 0; p < passes_.size(); ++p)
    for (const Use& u : passes_[p].uses) {
      bool write = accessInfo(u.access).write;
      std::string version = "r" + std::to_string(u.resource) + "_";
      if (write)
        dot << "  p" << p << " -> " << version << u.version + 1;
      else
        dot << "  " << version << u.version << " -> p" << p;
      dot << " [label=" << quoted(accessName(u.access)) << "];\n";
    }
  dot << "}\n";
  return dot.str();
}

}  // namespace bounce::fg
