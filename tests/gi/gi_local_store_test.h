#pragma once
// What the patch-store tests share (tests/gi/gi_local_store*.cpp): one Cornell Box store baked
// out of core in chunks of 64 patches, the global bake's patches, F and sender rows made with the
// same options, byte access to files (those of the bake-file tests), and a temporary directory
// per test.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <memory>

#include "engine/bake/bake_file.h"
#include "engine/bake/form_factors.h"
#include "engine/bake/patches.h"
#include "engine/bake/refine.h"
#include "engine/error.h"
#include "engine/local/patch_store.h"
#include "engine/local/store_bake.h"
#include "tests/gi/bake_file_test.h"

namespace bounce::local {

namespace fs = std::filesystem;

inline StoreParams cornellParams() {
  StoreParams p;
  p.patches.targetCount = 300;
  p.patches.samplesPerPatch = 4;
  p.formFactors.raysPerPatch = 256;
  p.formFactors.seed = 11;
  return p;
}
constexpr uint32_t kTestPatchesPerChunk = 64;

// The global bake of the same scene and options: what every store row must equal.
struct GlobalBake {
  scene::Scene source, render;
  uint64_t sceneHash = 0;
  bake::PatchSet patches;
  bake::SparseMatrix formFactors, sender;
};

inline const GlobalBake& cornellGlobal() {
  static const std::unique_ptr<GlobalBake> g = [] {
    auto b = std::make_unique<GlobalBake>();
    b->source = scene::loadScene(scene::builtinCornellBoxPath());
    b->sceneHash = scene::hashScene(b->source);
    const StoreParams p = cornellParams();
    const float size = bake::patchSizeForCount(b->source, p.patches.targetCount);
    b->render = bake::refineScene(b->source, size);
    b->patches = bake::buildPatches(b->render, size, p.patches);
    b->formFactors = bake::computeFormFactors(b->render, b->patches, p.formFactors);
    b->sender = bake::computeSenderSampleFormFactors(b->render, b->patches, p.formFactors);
    return b;
  }();
  return *g;
}

using bake::put;  // byte access to files: tests/gi/bake_file_test.h
using bake::readBytes;
using bake::writeBytes;

template <class T>
T get(const std::vector<uint8_t>& bytes, size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof v);  // the tests run on little-endian hosts
  return v;
}

// Recomputes the header's checksum, as a writer with a bug (or a forger) would.
inline void resealHeader(std::vector<uint8_t>& bytes) {
  put<uint64_t>(bytes, kStoreHeaderChecksumOffset, 0);
  put<uint64_t>(bytes, kStoreHeaderChecksumOffset, bake::bakeChecksum(bytes.data(), kStoreHeaderBytes));
}

// The temporary directory per test (dir_) is the bake-file tests'.
class StoreTest : public bake::BakeFileTest {
 protected:
  // The Cornell Box store, baked once for the whole test program (into its own folder).
  static const fs::path& cornellStore() {
    static const fs::path path = [] {
      const fs::path dir = fs::temp_directory_path() / ("bounce-gi-local-store-" + std::to_string(::getpid()));
      fs::create_directories(dir);
      const fs::path file = dir / "cornell-box.bounce-store";
      StoreBakeOptions o;
      o.patchesPerChunk = kTestPatchesPerChunk;
      bakeStore(cornellGlobal().source, cornellParams(), file, o);
      return file;
    }();
    return path;
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("bounce-gi-local-store-" + std::to_string(::getpid())), ec);
  }

  static StoreOpenResult openStore(const fs::path& path, const StoreParams& params = cornellParams()) {
    return PatchStore::open(path, cornellGlobal().sceneHash, params);
  }

  // Expects `state` with a message naming the file (and `what` when given).
  static void expectState(const fs::path& file, StoreState state, const std::string& what,
                          const StoreParams& params = cornellParams()) {
    const StoreOpenResult r = openStore(file, params);
    EXPECT_EQ(r.state, state) << r.message;
    EXPECT_FALSE(r.store);
    const char* word = state == StoreState::Corrupt ? ": corrupt (" : state == StoreState::Stale ? ": stale (" : ": ";
    EXPECT_NE(r.message.find(file.string() + word), std::string::npos) << r.message;
    EXPECT_NE(r.message.find(what), std::string::npos) << r.message;
  }
};

}  // namespace bounce::local
