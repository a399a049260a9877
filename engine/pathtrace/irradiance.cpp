// Irradiance at points on surfaces (PathTracer::irradiance): for each query, cosine-weighted
// paths started at the point, after next-event estimation there for the direct part.
#include <algorithm>
#include <chrono>
#include <string>

#include "engine/error.h"
#include "engine/pathtrace/light_sampling.h"
#include "engine/pathtrace/parallel_tasks.h"
#include "engine/pathtrace/path_integrator.h"
#include "engine/pathtrace/path_tracer.h"
#include "engine/pathtrace/scene_bvh.h"

namespace bounce::pathtrace {
namespace {

using Clock = std::chrono::steady_clock;
constexpr size_t kChunk = 32;  // queries per task

void checkQueries(const std::vector<PathTracer::IrradianceQuery>& queries, uint32_t samples) {
  if (samples == 0) throw Error("path tracer: irradiance needs at least 1 sample per point");
  for (size_t i = 0; i < queries.size(); ++i)
    if (!finite(queries[i].position) || !finite(queries[i].normal) || !(glm::length(queries[i].normal) > 0))
      throw Error("path tracer: irradiance query " + std::to_string(i) + " has a non-finite position or normal");
}

// The `samples` paths of query q appended to sc.paths, each with its shadow rays towards the
// lights (the direct part) and its first bounce direction (what it meets is indirect light).
void startPaths(const Tracer& tracer, const PathTracer::IrradianceQuery& query, size_t q, uint32_t samples,
                Tracer::Scratch& sc) {
  const glm::vec3 n = glm::normalize(query.normal);
  PathTracer::Impl::Hit h{};
  h.p = query.position;
  h.ng = h.ns = n;
  h.albedo = glm::vec3(kPi);  // lightSamples' radiance times pi: irradiance
  for (uint32_t k = 0; k < samples; ++k) {
    Tracer::Path p{};
    p.rng = Rng(tracer.settings.seed ^ 0x5bd1e995ull, q, k);
    p.beta = glm::vec3(1);
    p.bounce = 0;
    const uint32_t index = uint32_t(sc.paths.size());
    sc.paths.push_back(p);
    tracer.lightSamples(h, index, sc.paths.back(), sc);
    Tracer::Path& path = sc.paths.back();
    path.d = cosineDirection(n, path.rng);
    path.o = h.p + n * tracer.offset;
    path.tnear = 0;
    path.beta = glm::vec3(kPi);  // cosine-weighted: irradiance = pi * mean radiance
    path.bounce = 1;             // what the first hit sends back is indirect light
  }
}

// Queries [q0, q1) to the end of their paths, their mean direct and indirect irradiance into
// `result`.
void traceChunk(const Tracer& tracer, const std::vector<PathTracer::IrradianceQuery>& queries, size_t q0, size_t q1,
                uint32_t samples, Tracer::Scratch& sc, Counters& c, PathTracer::IrradianceResult& result) {
  sc.paths.clear();
  sc.shadows.clear();
  sc.refs.clear();
  for (size_t q = q0; q < q1; ++q) startPaths(tracer, queries[q], q, samples, sc);
  tracer.occlude(sc, c);  // the direct part: before trace() reuses the shadow rays
  tracer.trace(sc, c);
  for (size_t q = q0; q < q1; ++q) {
    glm::dvec3 d(0), ind(0);
    for (uint32_t k = 0; k < samples; ++k) {
      const Tracer::Path& p = sc.paths[(q - q0) * samples + k];
      if (!finite(p.direct) || !finite(p.indirect)) continue;
      d += glm::dvec3(p.direct);
      ind += glm::dvec3(p.indirect);
    }
    result.direct[q] = glm::vec3(d / double(samples));
    result.indirect[q] = glm::vec3(ind / double(samples));
  }
}

}  // namespace

PathTracer::IrradianceResult PathTracer::irradiance(const std::vector<IrradianceQuery>& queries,
                                                  const std::vector<scene::Light>& lightList, uint32_t samples,
                                                  const PathTraceSettings& s, const ProgressFn& progress,
                                                  const std::atomic<bool>* cancel) const {
  const auto start = Clock::now();
  checkQueries(queries, samples);
  const std::vector<LightInfo> lights = prepareLights(lightList);
  const Tracer tracer{*impl_, impl_->rtc, lights, s, offset_};
  IrradianceResult result;
  result.direct.assign(queries.size(), glm::vec3(0));
  result.indirect.assign(queries.size(), glm::vec3(0));

  const size_t chunks = (queries.size() + kChunk - 1) / kChunk;
  const size_t rounds = std::min<size_t>(chunks, 50);  // progress reports
  tbb::task_arena arena(s.jobs == 0 ? tbb::task_arena::automatic : int(s.jobs));
  uint64_t paths = 0;
  for (size_t round = 0; round < rounds && !result.cancelled; ++round) {
    const size_t c0 = chunks * round / rounds, c1 = chunks * (round + 1) / rounds;
    Counters counters;
    const bool complete =
        runTasks(arena, c0, c1, cancel, counters, [&](size_t chunk, Tracer::Scratch& sc, Counters& c) {
          const size_t q0 = chunk * kChunk, q1 = std::min(q0 + kChunk, queries.size());
          traceChunk(tracer, queries, q0, q1, samples, sc, c, result);
        });
    if (!complete) result.cancelled = true;
    paths += uint64_t(std::min(queries.size(), c1 * kChunk) - c0 * kChunk) * samples;
    if (progress && !result.cancelled) {
      PathTraceProgress p;
      p.samplesDone = uint32_t(round + 1);
      p.samplesTotal = uint32_t(rounds);
      p.seconds = std::chrono::duration<double>(Clock::now() - start).count();
      p.paths = paths;
      progress(p);
    }
  }
  if (result.cancelled) {
    std::fill(result.direct.begin(), result.direct.end(), glm::vec3(0));
    std::fill(result.indirect.begin(), result.indirect.end(), glm::vec3(0));
  }
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace bounce::pathtrace
