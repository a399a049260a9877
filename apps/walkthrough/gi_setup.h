#pragma once
// The walkthrough's GI: what --gi asks the renderer for and, unless --gi off, the bake it
// lights the scene with (loaded, or made and written when missing, stale or corrupt), with
// --gi auto's choice made once the bake is there.
#include <atomic>
#include <filesystem>
#include <memory>
#include <optional>

#include "apps/walkthrough/options.h"
#include "engine/bake/bake.h"
#include "engine/local/patch_store.h"
#include "engine/scene/scene.h"
#include "passes/renderer.h"

namespace bounce::walkthrough {

struct GiSetup {
  passes::RadiosityOptions options;
  std::optional<bake::Bake> baked;  // the global matrix; none with --gi off or local
  std::optional<local::PatchStore> store;  // --gi local: the scene-wide patch store
  scene::Scene renderScene;         // with a bake or store: the refined mesh its patches are made of
};

// The renderer of the setup: with the bake's radiosity, the store's local matrix, or no GI.
std::unique_ptr<passes::Renderer> makeRenderer(const vk::Context& ctx, const scene::Scene& scene, const GiSetup& gi,
                                               const passes::RendererSettings& settings, const Options& o);

// Prints what it loaded or baked and the method it chose. Throws bake::Cancelled when
// `cancel` is set while baking.
GiSetup setUpGi(const Options& o, const scene::Scene& scene, const std::filesystem::path& scenePath,
                const std::atomic<bool>* cancel);

// The temporal method's alias tables and matrix sizes and its settle frames (when it runs).
void describeTemporal(const passes::Renderer& renderer, const GiSetup& gi);

}  // namespace bounce::walkthrough
