#pragma once
// The sweep of one scene: what all its configurations share (one device, one frame, one
// reference, the output document), so that their ratios are comparable; the accuracy fields
// of a configuration's frame against the reference.
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/bench/accuracy.h"
#include "apps/bench/options.h"
#include "apps/common/progress_bar.h"
#include "engine/bake/progress.h"
#include "engine/colour/display_transform.h"
#include "engine/scene/scene.h"
#include "engine/vk/context.h"
#include "passes/renderer.h"

namespace bounce::bench {

struct SceneRun {
  const Options& o;
  const vk::Context& ctx;
  cli::ProgressBar& bar;           // the bake stages' progress (thread-safe)
  const bake::Progress& progress;  // reports to bar; stops on Ctrl-C
  nlohmann::json& out;             // the records document (records.cpp)
  std::string label;               // the record's "scene"
  scene::Scene source;
  uint64_t sceneHash = 0;          // the reference's key and the bakes'
  VkExtent2D extent{};
  passes::FrameParams frame;       // the scene's camera and lights
  const colour::DisplayTransform display{"Standard"};
  bool accuracy = false;
  FrameSet reference;
  std::filesystem::path imageDir;  // report/<scene>/ when a report is written
};

// A file-name-safe form of a label (every character but letters and digits a '-').
std::string slug(std::string s);

// Loads the scene `name` into s - cornell-box, sponza (from ../shared) or a glTF path - with its
// label, frame and image size.
void openScene(SceneRun& s, const std::string& name);

// The path-traced reference of the scene's frame (cached on disk), into s.reference and
// out["references"] (with its images in the report's folder).
void loadReference(SceneRun& s, const std::string& name);

// Accuracy fields (and, with a report, the images) of the renderer's current frame; `direct`
// holds the engine's direct-only frame of the same render mesh.
void addAccuracy(SceneRun& s, passes::Renderer& r, const FrameSet& direct, nlohmann::json& rec);
// Writes our full and indirect images and their error images against `reference` into the
// report's folder as <id>.png, <id>_indirect.png, ...; returns the record's "images".
nlohmann::json saveImages(SceneRun& s, const std::string& id, const FrameSet& ours, const FrameSet& reference);

}  // namespace bounce::bench
