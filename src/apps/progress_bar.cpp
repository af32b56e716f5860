// Terminal progress: a one-line bar on stderr, redrawn in place, only when stderr is a TTY and
// --quiet is not given. Library code reports through ProgressCallback and never prints.
#include <cstdio>
#include <memory>
#include <string>
#include <unistd.h>

#include "apps/commands.hpp"

namespace texforge::cli {

namespace {
thread_local ProgressCallback t_override;
}

ProgressOverride::ProgressOverride(ProgressCallback callback) : previous_(std::move(t_override)) {
  t_override = std::move(callback);
}
ProgressOverride::~ProgressOverride() { t_override = std::move(previous_); }

ProgressCallback progress_bar(const GlobalOptions& g) {
  if (t_override) return t_override;
  if (g.quiet || !::isatty(STDERR_FILENO)) return {};
  struct State {
    std::string stage;
    int last = -1;
  };
  auto st = std::make_shared<State>();
  return [st](std::string_view stage, double fraction) {
    const int pct = fraction < 0 ? 0 : fraction > 1 ? 100 : int(fraction * 100);
    if (stage == st->stage && pct == st->last) return;
    st->stage = std::string(stage);
    st->last = pct;
    const int width = 30, filled = pct * width / 100;
    std::fprintf(stderr, "\r%-12.12s [%.*s%*s] %3d%%", st->stage.c_str(), filled, "##############################",
                 width - filled, "", pct);
    if (pct == 100) std::fputc('\n', stderr);
    std::fflush(stderr);
  };
}

}  // namespace texforge::cli
