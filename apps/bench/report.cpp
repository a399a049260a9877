#include "apps/bench/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "engine/error.h"

namespace bounce::bench {
namespace {

using json = nlohmann::json;

const std::vector<std::string> kColumns = {
    "scene", "method", "patches", "target_patches", "rays_per_patch", "bounces", "compression", "Q", "w",
    "vertex_gather_rays", "width", "height", "frames", "gi_ms", "frame_ms", "gi_bytes", "bake_s_total", "ssim", "ssim_linear", "psnr",
    "rel_mse", "ssim_indirect", "ssim_indirect_linear", "psnr_indirect", "rel_mse_indirect", "ssim_direct",
    "indirect_energy_ratio", "rel_error_mean", "rel_error_max", "lag_frames", "flicker", "pareto"};

// A record's field by column name: params and resolution are flattened.
json field(const json& r, const std::string& column) {
  if (r.contains(column)) return r[column];
  if (r.contains("params") && r["params"].contains(column)) return r["params"][column];
  if (column == "width" && r.contains("resolution")) return r["resolution"][0];
  if (column == "height" && r.contains("resolution")) return r["resolution"][1];
  if (column == "bake_s_total" && r.contains("bake_s")) {
    double s = 0;
    for (const auto& [stage, v] : r["bake_s"].items()) s += v.get<double>();
    return s;
  }
  return nullptr;
}

std::string text(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_float()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
    return buf;
  }
  return v.dump();
}

std::string csvCell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string html(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

std::string methodColour(const std::string& m) {
  static const std::map<std::string, std::string> c = {
      {"multibounce", "#1f77b4"}, {"iterative", "#ff7f0e"}, {"iterative-sparse", "#d62728"}, {"temporal", "#2ca02c"},
      {"local", "#9467bd"},       {"virtual", "#8c564b"}};
  const auto it = c.find(m);
  return it == c.end() ? "#7f7f7f" : it->second;
}

std::vector<std::string> scenesOf(const json& doc) {
  std::vector<std::string> scenes;
  for (const json& r : doc["records"]) {
    const std::string s = r.value("scene", "");
    if (std::find(scenes.begin(), scenes.end(), s) == scenes.end()) scenes.push_back(s);
  }
  return scenes;
}

bool plottable(const json& r, const std::string& y) {
  return r.contains("gi_ms") && r.contains(y) && r["gi_ms"].is_number() && r[y].is_number() &&
         r["gi_ms"].get<double>() > 0;
}

// The Pareto front of `records` in (gi_ms, y), fastest first: sorted by time (ties: the more
// accurate first), each record more accurate than every faster one.
std::vector<const json*> paretoFront(std::vector<const json*> records, const std::string& y) {
  std::sort(records.begin(), records.end(), [&](const json* a, const json* b) {
    const double ta = (*a)["gi_ms"], tb = (*b)["gi_ms"];
    return ta != tb ? ta < tb : (*a)[y].get<double>() > (*b)[y].get<double>();
  });
  std::vector<const json*> front;
  for (const json* r : records)
    if (front.empty() || (*r)[y].get<double>() > (*front.back())[y].get<double>()) front.push_back(r);
  return front;
}

// Accuracy (y, SSIM) against GI ms per frame (x, log scale) of one scene's records.
std::string plot(const std::vector<const json*>& records, const std::string& y, const std::string& title) {
  constexpr double W = 800, H = 400, L = 64, R = 176, T = 32, B = 48;  // legend in the right margin
  std::vector<const json*> pts;
  for (const json* r : records)
    if (plottable(*r, y)) pts.push_back(r);
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' class='plot'>";
  s << "<text x='" << W / 2 << "' y='20' text-anchor='middle' font-weight='bold'>" << html(title) << "</text>";
  if (pts.empty()) {
    s << "<text x='" << W / 2 << "' y='" << H / 2 << "' text-anchor='middle'>no records with " << y
      << " and gi_ms</text></svg>";
    return s.str();
  }
  double x0 = 1e300, x1 = 0, y0 = 1, y1 = 0;
  for (const json* r : pts) {
    x0 = std::min(x0, (*r)["gi_ms"].get<double>()), x1 = std::max(x1, (*r)["gi_ms"].get<double>());
    y0 = std::min(y0, (*r)[y].get<double>()), y1 = std::max(y1, (*r)[y].get<double>());
  }
  const double lx0 = std::floor(std::log10(x0) * 4) / 4, lx1 = std::max(std::ceil(std::log10(x1) * 4) / 4, lx0 + 0.25);
  y0 = std::floor(y0 * 50) / 50, y1 = std::min(1.0, std::ceil(y1 * 50) / 50);
  if (y1 - y0 < 0.02) y0 = y1 - 0.02;
  auto px = [&](double v) { return L + (std::log10(v) - lx0) / (lx1 - lx0) * (W - L - R); };
  auto py = [&](double v) { return H - B - (v - y0) / (y1 - y0) * (H - T - B); };
  s << "<rect x='" << L << "' y='" << T << "' width='" << W - L - R << "' height='" << H - T - B
    << "' fill='none' stroke='#888'/>";
  for (double d = std::floor(lx0); d <= lx1 + 1e-9; d += 1) {  // decades and 2x, 5x
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = std::pow(10.0, d) * m;
      if (std::log10(v) < lx0 - 1e-9 || std::log10(v) > lx1 + 1e-9) continue;
      s << "<line x1='" << px(v) << "' x2='" << px(v) << "' y1='" << T << "' y2='" << H - B
        << "' stroke='#eee'/><text x='" << px(v) << "' y='" << H - B + 16 << "' text-anchor='middle' font-size='11'>"
        << text(json(v)) << "</text>";
    }
  }
  for (int i = 0; i <= 4; ++i) {
    const double v = y0 + (y1 - y0) * i / 4;
    s << "<line x1='" << L << "' x2='" << W - R << "' y1='" << py(v) << "' y2='" << py(v)
      << "' stroke='#eee'/><text x='" << L - 6 << "' y='" << py(v) + 4 << "' text-anchor='end' font-size='11'>";
    char buf[16];
    std::snprintf(buf, sizeof buf, "%.3f", v);
    s << buf << "</text>";
  }
  s << "<text x='" << (L + W - R) / 2 << "' y='" << H - 10 << "' text-anchor='middle'>GI GPU ms per frame (log)</text>";
  s << "<text transform='translate(16," << (T + H - B) / 2 << ") rotate(-90)' text-anchor='middle'>" << y
    << "</text>";
  std::string path;
  for (const json* r : paretoFront(pts, y)) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s%.1f,%.1f", path.empty() ? "M" : " L", px((*r)["gi_ms"]), py((*r)[y]));
    path += buf;
  }
  s << "<path d='" << path << "' fill='none' stroke='#d62728' stroke-width='1.5' stroke-dasharray='4 3'/>";
  for (const json* r : pts) {
    const bool uncompressed = field(*r, "compression") == "none";  // drawn open
    const std::string c = methodColour(r->value("method", ""));
    s << "<circle cx='" << px((*r)["gi_ms"]) << "' cy='" << py((*r)[y]) << "' r='5' stroke='" << c
      << "' stroke-width='2' fill='" << (uncompressed ? "white" : c.c_str())
      << "'><title>" << html(recordLabel(*r)) << ": " << y << " " << text((*r)[y]) << ", " << text((*r)["gi_ms"])
      << " ms</title></circle>";
  }
  // Legend: the methods present.
  std::vector<std::string> methods;
  for (const json* r : pts)
    if (std::find(methods.begin(), methods.end(), r->value("method", "")) == methods.end())
      methods.push_back(r->value("method", ""));
  const double lx = W - R + 16;
  for (size_t i = 0; i < methods.size(); ++i)
    s << "<circle cx='" << lx << "' cy='" << T + 14 + 18 * i << "' r='5' fill='" << methodColour(methods[i])
      << "'/><text x='" << lx + 10 << "' y='" << T + 18 + 18 * i << "' font-size='12'>" << html(methods[i]) << "</text>";
  const double ly = T + 18 + 18 * methods.size();
  s << "<circle cx='" << lx << "' cy='" << ly - 4 << "' r='5' fill='white' stroke='#1f77b4' stroke-width='2'/>"
    << "<text x='" << lx + 10 << "' y='" << ly << "' font-size='12'>uncompressed</text>"
    << "<line x1='" << lx - 6 << "' x2='" << lx + 6 << "' y1='" << ly + 14 << "' y2='" << ly + 14
    << "' stroke='#d62728' stroke-width='1.5' stroke-dasharray='4 3'/><text x='" << lx + 10 << "' y='" << ly + 18
    << "' font-size='12'>Pareto front</text>";
  s << "</svg>";
  return s.str();
}

std::string img(const json& r, const std::string& key, const std::string& caption) {
  if (!r.contains("images") || !r["images"].contains(key)) return "";
  const std::string src = r["images"][key];
  return "<figure><a href='" + html(src) + "'><img src='" + html(src) + "'></a><figcaption>" + html(caption) +
         "</figcaption></figure>";
}

}  // namespace

std::string recordLabel(const json& r) {
  std::string s = r.value("method", "?");
  const json p = r.value("params", json::object());
  if (p.contains("bounces")) s += " K=" + text(p["bounces"]);
  if (p.contains("Q")) s += " Q=" + text(p["Q"]);
  if (p.contains("w")) s += " w=" + text(p["w"]);
  if (p.contains("compression")) s += " " + text(p["compression"]);
  if (p.contains("vertex_gather_rays")) s += " vertex-gather " + text(p["vertex_gather_rays"]);
  if (p.contains("patches")) s += " " + text(p["patches"]) + "p";
  if (p.contains("rays_per_patch")) s += " " + text(p["rays_per_patch"]) + "r";
  return s;
}

void markPareto(json& doc) {
  std::set<const json*> front;
  for (const std::string& scene : scenesOf(doc)) {
    std::vector<const json*> recs;
    for (const json& r : doc["records"])
      if (r.value("scene", "") == scene && plottable(r, "ssim")) recs.push_back(&r);
    for (const json* r : paretoFront(recs, "ssim")) front.insert(r);
  }
  for (json& r : doc["records"])
    if (plottable(r, "ssim")) r["pareto"] = front.count(&r) > 0;
}

void writeCsv(const std::filesystem::path& path, const json& doc) {
  std::ofstream f(path);
  if (!f) throw Error(path.string() + ": cannot write");
  for (size_t i = 0; i < kColumns.size(); ++i) f << (i ? "," : "") << kColumns[i];
  f << "\n";
  for (const json& r : doc["records"]) {
    for (size_t i = 0; i < kColumns.size(); ++i) f << (i ? "," : "") << csvCell(text(field(r, kColumns[i])));
    f << "\n";
  }
  if (!f) throw Error(path.string() + ": write failed");
}

void writeHtml(const std::filesystem::path& dir, const json& doc) {
  std::ostringstream h;
  h << "<!DOCTYPE html><html><head><meta charset='utf-8'><title>bounce accuracy vs time</title><style>"
       "body{font-family:sans-serif;margin:24px;max-width:1400px}table{border-collapse:collapse;font-size:12px}"
       "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f4f4f4}"
       "tr.pareto{background:#fff3e0}td.l{text-align:left}figure{display:inline-block;margin:4px;"
       "text-align:center;font-size:12px}figure img{width:256px;image-rendering:pixelated}.plot{margin:8px}"
       "</style></head><body>";
  h << "<h1>bounce: accuracy against GI time</h1><p>Version <code>" << html(doc.value("bounce_version", "?"))
    << "</code> on <b>" << html(doc.value("device", "?")) << "</b>, CPU " << html(doc.value("cpu", "?"))
    << ". GI time is the median GPU time per frame of the GI passes (passes named <code>gi *</code>); "
       "accuracy is SSIM (Wang et al. 2004, 11x11 Gaussian window, sigma 1.5, mean of R, G, B of the display "
       "images) against the path-traced reference. The indirect-only image is the full frame minus the "
       "direct-only frame. Records on the Pareto front (no other record at once faster and more accurate in "
       "the full image) are highlighted. Hover a point for its configuration.</p>";
  for (const std::string& scene : scenesOf(doc)) {
    std::vector<const json*> recs;
    for (const json& r : doc["records"])
      if (r.value("scene", "") == scene) recs.push_back(&r);
    h << "<h2>" << html(scene) << "</h2>";
    if (doc.contains("references") && doc["references"].contains(scene)) {
      const json& ref = doc["references"][scene];
      h << "<p>Reference: " << text(ref.value("spp", json())) << " spp path-traced, " << text(ref.value("width", json()))
        << "x" << text(ref.value("height", json())) << (ref.value("cached", false) ? " (from the cache)" : "")
        << ". Its even- and odd-sample halves (" << text(ref.value("half_spp", json()))
        << " spp each) agree to SSIM " << text(ref.value("self_ssim_half", json()))
        << ": the reference's own noise, which lowers every SSIM below against it.</p>";
    }
    h << plot(recs, "ssim", scene + ": full image SSIM") << plot(recs, "ssim_indirect", scene + ": indirect-only SSIM");
    if (doc.contains("references") && doc["references"].contains(scene)) {
      const json& ref = doc["references"][scene];
      h << "<h3>Reference</h3>" << img(ref, "full", "reference, full") << img(ref, "indirect", "reference, indirect")
        << img(ref, "direct", "reference, direct");
    }
    h << "<h3>Pareto front: ours, reference, error</h3><p>Error images: relative error of linear luminance, "
         "|ours - reference| / (reference + 0.01), black 0 to yellow 50% and above.</p>";
    for (const json* r : recs) {
      if (!r->value("pareto", false)) continue;
      h << "<div><b>" << html(recordLabel(*r)) << "</b>: SSIM " << text(field(*r, "ssim")) << ", indirect "
        << text(field(*r, "ssim_indirect")) << ", GI " << text(field(*r, "gi_ms")) << " ms<br>"
        << img(*r, "full", "ours, full") << img(*r, "error", "error, full") << img(*r, "indirect", "ours, indirect")
        << img(*r, "error_indirect", "error, indirect") << "</div>";
    }
    h << "<h3>All records</h3><table><tr>";
    for (const std::string& c : kColumns)
      if (c != "scene") h << "<th>" << c << "</th>";
    h << "</tr>";
    for (const json* r : recs) {
      h << "<tr" << (r->value("pareto", false) ? " class='pareto'" : "") << ">";
      for (const std::string& c : kColumns)
        if (c != "scene") h << "<td" << (c == "method" || c == "compression" ? " class='l'" : "") << ">"
                            << html(text(field(*r, c))) << "</td>";
      h << "</tr>";
    }
    h << "</table>";
  }
  h << "</body></html>\n";
  std::filesystem::create_directories(dir);
  std::ofstream f(dir / "index.html");
  f << h.str();
  if (!f) throw Error((dir / "index.html").string() + ": cannot write");
}

}  // namespace bounce::bench
