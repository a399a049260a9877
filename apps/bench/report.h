#pragma once
// What the sweep writes besides the JSON records: the same records as CSV, the Pareto front
// of accuracy against GI time, and a self-contained HTML report (inline SVG plots, images
// next to it in the report folder, no scripts or network).
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace bounce::bench {

// Sets "pareto": true/false on every record with gi_ms and ssim: true when no record of the
// same scene is at least as fast and at least as accurate (SSIM of the full image), and
// strictly better in one of the two.
void markPareto(nlohmann::json& doc);

// A short readable name of a record's configuration ("multibounce K=inf block16 1024p 256r").
std::string recordLabel(const nlohmann::json& record);

// One row per record; columns in a fixed order (the record fields docs/measurements.md and
// the targets use), empty where a record lacks the field.
void writeCsv(const std::filesystem::path& path, const nlohmann::json& doc);

// dir/index.html for the records in doc: per scene the accuracy-vs-time plots (full and
// indirect-only SSIM against GI ms per frame, log time axis, Pareto front drawn), the
// reference's and the Pareto records' images (record["images"], paths relative to dir) and
// the table of every record.
void writeHtml(const std::filesystem::path& dir, const nlohmann::json& doc);

}  // namespace bounce::bench
