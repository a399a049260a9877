// Form factors past occluders: one-sided surfaces block from behind, double-sided ones from both
// sides, alpha-masked ones only where their texture is opaque.
#include "engine/bake/form_factors.h"

#include <gtest/gtest.h>
#include <sys/resource.h>

#include <atomic>
#include <cmath>
#include <iostream>
#include <mutex>
#include <string>
#include <vector>

#include "engine/error.h"
#include "tests/gi/form_factor_test.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;
using namespace bounce::bake;

TEST(FormFactors, OneSidedOccluderBlocksFromBehind) {
  const uint32_t R = 1u << 14;
  Builder open = facingSquares();
  open.finish();
  SparseMatrix F0 = computeFormFactors(open.scene, open.patches, withRays(R));
  EXPECT_NEAR(at(F0, 0, 1), kOpposite, fourSigma(kOpposite, R));
  EXPECT_NEAR(at(F0, 1, 0), kOpposite, fourSigma(kOpposite, R));

  // A 3 x 3 square at z = 0.5 between them, one-sided, its front towards +z: patch 0's rays meet
  // its back and are absorbed; patch 1 sees its front.
  Builder back = facingSquares();
  back.quadGrid({-1, -1, 0.5f}, {3, 0, 0}, {0, 3, 0}, 1, false);
  back.finish();
  SparseMatrix F = computeFormFactors(back.scene, back.patches, withRays(R));
  EXPECT_EQ(at(F, 0, 1), 0.0f);
  EXPECT_EQ(at(F, 0, 2), 0.0f);
  EXPECT_EQ(F.rowSum(0), 0.0);
  EXPECT_EQ(at(F, 1, 0), 0.0f);
  EXPECT_GT(at(F, 1, 2), 0.8f);  // a 3 x 3 square at distance 0.5 fills most of the hemisphere

  // Double-sided, the same square counts for both.
  Builder both = facingSquares();
  scene::Material two;
  two.doubleSided = true;
  both.quadGrid({-1, -1, 0.5f}, {3, 0, 0}, {0, 3, 0}, 1, false, both.addMaterial(two));
  both.finish();
  SparseMatrix G = computeFormFactors(both.scene, both.patches, withRays(R));
  EXPECT_EQ(at(G, 0, 1), 0.0f);
  EXPECT_GT(at(G, 0, 2), 0.8f);
  EXPECT_NEAR(at(G, 0, 2), at(G, 1, 2), fourSigma(0.85, R) * 1.5);
}

TEST(FormFactors, AlphaMaskedOccluder) {
  const uint32_t R = 1u << 14;
  Builder open = facingSquares();
  open.finish();
  SparseMatrix F0 = computeFormFactors(open.scene, open.patches, withRays(R));

  // Fully transparent (alpha factor 0.2 < cutoff 0.5): rays pass as if it were not there (the
  // same patch size keeps the other rays identical). Its own rays still leave it.
  Builder clear = facingSquares();
  scene::Material glass;
  glass.alphaMode = scene::AlphaMode::Mask;
  glass.baseColorFactor = {1, 1, 1, 0.2f};
  glass.doubleSided = true;
  clear.quadGrid({-1, -1, 0.5f}, {3, 0, 0}, {0, 3, 0}, 1, false, clear.addMaterial(glass));
  clear.finish();
  clear.patches.patchSize = open.patches.patchSize;
  SparseMatrix F = computeFormFactors(clear.scene, clear.patches, withRays(R));
  EXPECT_EQ(at(F, 0, 1), at(F0, 0, 1));
  EXPECT_EQ(at(F, 1, 0), at(F0, 1, 0));
  EXPECT_EQ(F.rowSum(0), F0.rowSum(0));
  EXPECT_EQ(at(F, 0, 2), 0.0f);
  EXPECT_EQ(at(F, 1, 2), 0.0f);
  // With alpha 0.6 >= 0.5 the same square is opaque.
  clear.scene.materials.back().baseColorFactor.a = 0.6f;
  SparseMatrix G = computeFormFactors(clear.scene, clear.patches, withRays(R));
  EXPECT_EQ(at(G, 0, 1), 0.0f);
  EXPECT_GT(at(G, 0, 2), 0.8f);

  // A texture whose left half (u < 0.5) is transparent: the same as an opaque half square.
  Builder half = facingSquares();
  scene::Texture tex;
  tex.name = "half";
  tex.width = 2;
  tex.height = 1;
  tex.rgba8 = {255, 255, 255, 0, 255, 255, 255, 255};
  half.scene.textures.push_back(tex);
  scene::Material cut;
  cut.alphaMode = scene::AlphaMode::Mask;
  cut.baseColorTexture = 0;
  cut.doubleSided = true;
  half.quadGrid({0, 0, 0.5f}, {1, 0, 0}, {0, 1, 0}, 1, false, half.addMaterial(cut));
  half.finish();
  SparseMatrix H = computeFormFactors(half.scene, half.patches, withRays(R));

  Builder solid = facingSquares();
  scene::Material two;
  two.doubleSided = true;
  solid.quadGrid({0.5f, 0, 0.5f}, {0.5f, 0, 0}, {0, 1, 0}, 1, false, solid.addMaterial(two));
  solid.finish();
  SparseMatrix S = computeFormFactors(solid.scene, solid.patches, withRays(R));
  std::cout << "half-masked: F01 " << at(H, 0, 1) << " F02 " << at(H, 0, 2) << "; opaque half: F01 "
            << at(S, 0, 1) << " F02 " << at(S, 0, 2) << "; open F01 " << at(F0, 0, 1) << "\n";
  EXPECT_GT(at(H, 0, 2), 0.1f);
  EXPECT_LT(at(H, 0, 1), at(F0, 0, 1) - 0.05f);
  EXPECT_GT(at(H, 0, 1), 0.02f);
  EXPECT_NEAR(at(H, 0, 1), at(S, 0, 1), 4.0 / R);
  EXPECT_NEAR(at(H, 0, 2), at(S, 0, 2), 4.0 / R);
}

