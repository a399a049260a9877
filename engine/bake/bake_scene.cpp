#include "engine/bake/bake_scene.h"

#include <chrono>
#include <cstdio>
#include <system_error>

#include "engine/bake/bake_file.h"
#include "engine/error.h"

namespace bounce::bake {
namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void logLine(std::string* log, const std::string& line) {
  if (log) {
    *log += line;
    *log += '\n';
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
}

}  // namespace

Bake bakeScene(const scene::Scene& source, const BakeParams& params, scene::Scene* renderScene,
               const Progress& progress) {
  using Clock = std::chrono::steady_clock;
  Bake bake;
  bake.params = params;
  bake.sceneHash = scene::hashScene(source);
  const unsigned jobs = params.formFactors.jobs;

  auto start = Clock::now();
  const float size = params.patches.patchSize > 0 ? params.patches.patchSize
                                                  : patchSizeForCount(source, params.patches.targetCount);
  scene::Scene local;
  scene::Scene& render = renderScene ? *renderScene : local;
  render = refineScene(source, size, progress);
  progress.throwIfCancelled();
  bake.patches = buildPatches(render, size, params.patches, progress);
  bake.stageSeconds.emplace_back("patches", secondsSince(start));
  progress.throwIfCancelled();

  start = Clock::now();
  bake.formFactors = computeFormFactors(render, bake.patches, params.formFactors, progress, &bake.formFactorStats);
  bake.stageSeconds.emplace_back("form factors", secondsSince(start));
  progress.throwIfCancelled();

  if (params.vertexGather.rays > 0) {
    start = Clock::now();
    VertexGatherOptions vg = params.vertexGather;
    vg.jobs = jobs;
    vg.seed = params.formFactors.seed;
    bake.vertexGather = computeVertexGather(render, bake.patches, vg, progress);
    bake.stageSeconds.emplace_back("vertex gather", secondsSince(start));
    progress.throwIfCancelled();
  }

  start = Clock::now();
  std::vector<glm::vec3> albedo(bake.patches.size());
  for (size_t i = 0; i < albedo.size(); ++i) albedo[i] = bake.patches.patches[i].albedo;
  std::vector<DenseRGB> transport = transportMatrices(bake.formFactors, albedo, {params.bounces}, jobs, progress);
  if (transport.size() != 1) throw Error("bake: transportMatrices returned " + std::to_string(transport.size()) +
                                         " matrices for one bounce count");
  bake.stageSeconds.emplace_back("transport", secondsSince(start));
  progress.throwIfCancelled();

  if (params.compression == Compression::None) {
    bake.dense = std::move(transport.front());
  } else {
    start = Clock::now();
    progress("compression", 0);  // compressMatrix() reports nothing itself
    const uint32_t blockSize = params.compression == Compression::Block8 ? 8 : 16;
    const bool separate =
        separatesFirstBounce(params.firstBounce, params.bounces, bake.formFactors, transport.front(), blockSize);
    bake.matrix = separate ? compressWithoutFirstBounce(transport.front(), bake.formFactors, blockSize, jobs,
                                                        params.dropBudget)
                           : compressMatrix(transport.front(), blockSize, jobs, params.dropBudget);
    transport.clear();  // the dense matrix can be hundreds of MB: gone before anything else
    progress("compression", 1);
    bake.stageSeconds.emplace_back("compression", secondsSince(start));
    progress.throwIfCancelled();

    if (bake.matrix.firstBounceSeparate && params.senderSamples) {
      start = Clock::now();
      bake.senderFormFactors = computeSenderSampleFormFactors(render, bake.patches, params.formFactors, progress);
      bake.stageSeconds.emplace_back("sender samples", secondsSince(start));
      progress.throwIfCancelled();
    }

    // Always (0.48x the block16 matrix's bytes, a small part of the bake's time), so that a
    // bake serves every GI method.
    start = Clock::now();
    bake.aliasTables = buildRowAliasTables(bake.matrix, jobs, progress);
    bake.stageSeconds.emplace_back("alias tables", secondsSince(start));
    progress.throwIfCancelled();
  }
  return bake;
}

scene::Scene renderSceneFor(const scene::Scene& source, const Bake& bake) {
  scene::Scene render = refineScene(source, bake.patches.patchSize);
  if (render.vertices.size() != bake.patches.vertexWeights.size() ||
      render.triangleCount() != bake.patches.trianglePatch.size())
    throw Error("the bake does not fit this scene: its render mesh has " + std::to_string(render.vertices.size()) +
                " vertices and " + std::to_string(render.triangleCount()) + " triangles, the bake " +
                std::to_string(bake.patches.vertexWeights.size()) + " and " +
                std::to_string(bake.patches.trianglePatch.size()));
  return render;
}

Bake loadOrBake(const std::filesystem::path& path, const scene::Scene& source, const BakeParams& params,
                scene::Scene* renderScene, const Progress& progress, std::string* log, bool force) {
  const std::string name = path.string();
  std::string why;
  if (force) {
    why = name + ": rebaking (forced)";
  } else {
    BakeFileResult r = readBakeFile(path, scene::hashScene(source), params);
    if (r.state == BakeFileState::Ok) {
      try {
        scene::Scene render = renderSceneFor(source, *r.bake);
        if (renderScene) *renderScene = std::move(render);
        logLine(log, name + ": loaded");
        return std::move(*r.bake);
      } catch (const Error& e) {
        // Same scene hash and parameters but another mesh: a bake of another build.
        why = name + ": stale (" + e.what() + "), rebaking";
      }
    } else {
      why = r.message + (r.state == BakeFileState::Missing ? ", baking" : ", rebaking");
    }
  }
  logLine(log, why);

  Bake bake = bakeScene(source, params, renderScene, progress);
  progress.throwIfCancelled();  // cancelled after the last stage: still no file
  try {
    std::error_code ec;
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
    if (ec) throw Error(name + ": cannot create its folder (" + ec.message() + ")");
    writeBakeFile(path, bake);
    logLine(log, "wrote " + name);
  } catch (const Error& e) {
    logLine(log, std::string("warning: ") + e.what() + "; using the bake without saving it");
  }
  return bake;
}

}  // namespace bounce::bake
