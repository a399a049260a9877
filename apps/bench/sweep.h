#pragma once
// The sweep of one scene: its reference, then per target patch count one patch set, per ray
// count one bake of it, and per K each method's records (multibounce_sweep.cpp,
// temporal_sweep.cpp), with a summary per bake and the form factors' noise per patch set.
#include <string>

#include <nlohmann/json.hpp>

#include "apps/bench/options.h"
#include "apps/common/progress_bar.h"
#include "engine/bake/progress.h"
#include "engine/vk/context.h"

namespace bounce::bench {

// Appends to out's records, summary, references and form_factor_noise; saves after each patch
// count. Throws bake::Cancelled on Ctrl-C.
void sweepScene(const vk::Context& ctx, const Options& o, const std::string& name, nlohmann::json& out,
                cli::ProgressBar& bar, const bake::Progress& progress);

}  // namespace bounce::bench
