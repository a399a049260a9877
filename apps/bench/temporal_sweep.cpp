#include "apps/bench/temporal_sweep.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "apps/bench/measure.h"
#include "apps/common/clock.h"

namespace bounce::bench {
namespace {

using json = nlohmann::json;

const VkExtent2D kSmall{64, 64};     // the frames whose per-patch H is compared
constexpr uint32_t kMovingFrames = 32;  // of the smoothly moving light

// The scene's lights moved by t in [-1, 1]: positional lights shifted along x by t * 15 % of
// the bounds' width (the Cornell Box's light stays in the ceiling), directional lights turned
// by t * 20 degrees about the vertical. t = 0 is the scene's own lighting.
std::vector<scene::Light> movedLights(const std::vector<scene::Light>& base, const scene::Bounds& bounds, double t) {
  std::vector<scene::Light> out = base;
  const float angle = float(t) * glm::radians(20.0f), c = std::cos(angle), sn = std::sin(angle);
  for (scene::Light& l : out) {
    if (l.type == scene::LightType::Directional) {
      const glm::vec3 d = l.direction;
      l.direction = glm::normalize(glm::vec3(c * d.x + sn * d.z, d.y, -sn * d.x + c * d.z));
    } else {
      l.position.x += float(t) * 0.15f * bounds.size().x;
    }
  }
  return out;
}

// The moving light's position at frame k: a slow sine (a full period is 128 frames).
std::vector<scene::Light> movingLights(const SceneRun& s, uint32_t k) {
  return movedLights(s.frame.lights, s.source.bounds, std::sin(2.0 * M_PI * k / 128.0));
}

// What the temporal estimates are compared with: the exact gathers (the multi-bounce renderer
// of the same matrix) at the jumped lights and along the moving light.
struct ExactGathers {
  std::vector<scene::Light> jumped;
  std::vector<glm::vec3> atJumped;
  std::vector<std::vector<glm::vec3>> moving;  // per frame
};

ExactGathers exactGathers(SceneRun& s, const scene::Scene& render, const bake::Bake& b) {
  passes::Renderer exactRenderer(s.ctx, render, {}, &b);
  auto exactAt = [&](const std::vector<scene::Light>& lights) {
    passes::FrameParams f = s.frame;
    f.lights = lights;
    exactRenderer.renderOffscreen(f, kSmall, false);
    return exactRenderer.radiosity()->readIrradiance();
  };
  ExactGathers e;
  e.jumped = movedLights(s.frame.lights, s.source.bounds, 1.0);
  e.atJumped = exactAt(e.jumped);
  for (uint32_t f = 0; f < kMovingFrames; ++f) e.moving.push_back(exactAt(movingLights(s, f)));
  return e;
}

// One temporal renderer and the frames it has run, for the measures that follow each other.
struct TemporalRun {
  SceneRun& s;
  passes::Renderer& r;
  passes::RadiosityPasses& gi;
  const bake::PatchSet& patches;
  std::vector<glm::vec3> previous;  // H of the frame before
};

// Forced flicker: 8 more frames that keep blending (an engine that never stops the pass);
// mean over frames of sum |lum(H_t - H_t-1)| / sum lum H_t-1 (area-weighted).
double forcedFlicker(TemporalRun& t) {
  passes::FrameParams f = t.s.frame;
  f.forceGi = true;
  double forced = 0;
  for (int k = 0; k < 8; ++k) {
    t.r.renderOffscreen(f, kSmall, false);
    const std::vector<glm::vec3> now = t.gi.readIrradiance();
    forced += energyError(now, t.previous, t.patches) / 8;
    t.previous = now;
  }
  return forced;
}

// Lag: the lights jump; frames as a user runs them (the pass runs while it settles, then
// stops). The same frames give the frame-to-frame change while it settles and after
// (flicker: static light, as the user sees it). Then its steady-state error at the new
// lights: the mean of 8 blended frames. Fills lag_frames, lag_error, flicker, settling_change
// and steady_error.
void lagAfterJump(TemporalRun& t, const ExactGathers& exact, json& rec) {
  passes::FrameParams f = t.s.frame;
  f.forceGi = false;
  f.lights = exact.jumped;
  const uint32_t settle = t.gi.settleFrames(), lagCount = std::max(16u, settle + 8);
  std::vector<double> lag;
  double settling = 0, flicker = 0;
  for (uint32_t k = 0; k < lagCount; ++k) {
    t.r.renderOffscreen(f, kSmall, false);
    const std::vector<glm::vec3> now = t.gi.readIrradiance();
    lag.push_back(energyError(now, exact.atJumped, t.patches));
    const double change = energyError(now, t.previous, t.patches);  // against the frame before
    if (k >= 1 && k < settle) settling += change / std::max(1u, settle - 1);
    if (k >= settle) flicker += change / (lagCount - settle);
    t.previous = now;
  }
  rec["flicker"] = flicker;
  rec["settling_change"] = settling;
  f.forceGi = true;
  double steady = 0;
  for (int k = 0; k < 8; ++k) {
    t.r.renderOffscreen(f, kSmall, false);
    steady += energyError(t.gi.readIrradiance(), exact.atJumped, t.patches) / 8;
  }
  uint32_t lagFrames = 0;
  while (lagFrames < lag.size() && lag[lagFrames] > 2 * steady) ++lagFrames;  // size(): never
  rec["lag_frames"] = lagFrames + 1;  // the jump's own frame is frame 1
  rec["lag_error"] = lag;             // per frame after the jump
  rec["steady_error"] = steady;
}

// A smoothly moving light: the error of every frame against that frame's exact gather
// (moving_error: the mean after 4 frames, moving_error_max).
void movingLightError(TemporalRun& t, const ExactGathers& exact, json& rec) {
  passes::FrameParams f = t.s.frame;
  f.forceGi = false;
  double moving = 0, movingMax = 0;
  for (uint32_t k = 0; k < kMovingFrames; ++k) {
    f.lights = movingLights(t.s, k);
    t.r.renderOffscreen(f, kSmall, false);
    const double e = energyError(t.gi.readIrradiance(), exact.moving[k], t.patches);
    if (k >= 4) moving += e / (kMovingFrames - 4), movingMax = std::max(movingMax, e);
  }
  rec["moving_error"] = moving;
  rec["moving_error_max"] = movingMax;
}

void printRecord(const json& rec, uint32_t q, float w, const Timing& t, double forced) {
  std::printf("  temporal    Q=%-3u w=%.3g    gi %7.3f ms  frame %7.3f ms", q, w, t.giMs, t.frameMs);
  if (rec.contains("ssim"))
    std::printf("  SSIM %.4f  indirect %.4f", rec["ssim"].get<double>(), rec["ssim_indirect"].get<double>());
  std::printf("  lag %u  flicker %.2f%% (forced %.2f%%)  error %.2f%% (moving %.2f%%)\n",
              rec["lag_frames"].get<uint32_t>(), 100 * rec["flicker"].get<double>(), 100 * forced,
              100 * rec["steady_error"].get<double>(), 100 * rec["moving_error"].get<double>());
}

}  // namespace

void sweepTemporal(SceneRun& s, const scene::Scene& render, bake::Bake& b, const std::vector<glm::vec3>& exact,
                   const FrameSet& direct, const json& base) {
  const double t0 = cli::nowSeconds();
  b.aliasTables = bake::buildRowAliasTables(b.matrix, s.o.jobs, s.progress);
  const double tableSeconds = cli::nowSeconds() - t0;
  s.bar.finish();
  const ExactGathers exactElsewhere = exactGathers(s, render, b);

  for (float w : s.o.blends)
    for (uint32_t q : s.o.samples) {
      stopIfInterrupted();
      passes::RendererSettings settings;
      settings.gi.method = passes::GiMethod::Temporal;
      settings.gi.temporal.samples = q;
      settings.gi.temporal.blend = w;
      passes::Renderer r(s.ctx, render, settings, &b);
      passes::RadiosityPasses& gi = *r.radiosity();
      const Timing t = measure(r, s.frame, s.extent, s.o.frames);
      json rec = base;
      rec["method"] = "temporal";
      rec["params"]["Q"] = q;
      rec["params"]["w"] = w;
      rec.update(timingJson(t));
      rec["gi_bytes"] = gi.bytes();
      rec["alias_table_bytes"] = gi.temporal()->tableBytes();
      rec["matrix_bytes"] = bake::storedBytes(b.matrix, b.formFactors);
      rec["bake_s"]["alias tables"] = tableSeconds;
      rec["settle_frames"] = gi.settleFrames();
      // Steady state at the scene's lights (the measured frames kept blending with a = 1 - w).
      TemporalRun run{s, r, gi, b.patches, gi.readIrradiance()};
      const auto [mean, worst] = patchError(run.previous, exact);
      rec["rel_error_mean"] = mean;
      rec["rel_error_max"] = worst;
      rec["rel_error_energy"] = energyError(run.previous, exact, b.patches);
      addAccuracy(s, r, direct, rec);
      const double forced = forcedFlicker(run);
      rec["flicker_forced"] = forced;
      lagAfterJump(run, exactElsewhere, rec);
      movingLightError(run, exactElsewhere, rec);
      printRecord(rec, q, w, t, forced);
      s.out["records"].push_back(rec);
    }
}

}  // namespace bounce::bench
