#pragma once
// The walkthrough's GI: what --gi asks the renderer for and, unless --gi off, the bake it
// lights the scene with (loaded, or made and written when missing, stale or corrupt), with
// --gi auto's choice made once the bake is there.
#include <atomic>
#include <filesystem>
#include <optional>

#include "apps/walkthrough/options.h"
#include "engine/bake/bake.h"
#include "engine/scene/scene.h"
#include "passes/renderer.h"

namespace bounce::walkthrough {

struct GiSetup {
  passes::RadiosityOptions options;
  std::optional<bake::Bake> baked;  // none with --gi off
  scene::Scene renderScene;         // with a bake: the refined mesh its patches are made of
};

// Prints what it loaded or baked and the method it chose. Throws bake::Cancelled when
// `cancel` is set while baking.
GiSetup setUpGi(const Options& o, const scene::Scene& scene, const std::filesystem::path& scenePath,
                const std::atomic<bool>* cancel);

// The temporal method's alias tables and matrix sizes and its settle frames (when it runs).
void describeTemporal(const passes::Renderer& renderer, const GiSetup& gi);

}  // namespace bounce::walkthrough
