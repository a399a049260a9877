#include "apps/common/app_main.h"

#include "engine/bake/progress.h"

namespace bounce::cli {

int fail(const App& app, const char* what, int code) {
  std::fprintf(stderr, "%s: error: %s\n", app.name, what);
  return code;
}

int runGuarded(const App& app, const std::function<int()>& run) {
  try {
    return run();
  } catch (const BadInput& e) {
    return fail(app, e.what(), kExitBadInput);
  } catch (const bake::Cancelled& e) {
    if (!app.interrupted) return fail(app, e.what(), kExitFailed);
    std::fprintf(stderr, "%s\n", app.interrupted);
    return kExitInterrupted;
  } catch (const std::exception& e) {
    return fail(app, e.what(), kExitFailed);
  }
}

}  // namespace bounce::cli
