// Progress reporting: long operations take a ProgressCallback and call it with their stage name
// and a fraction in [0, 1]. Library code never prints; the CLI turns calls into a terminal bar.
#pragma once

#include <functional>
#include <string_view>

namespace texforge {

using ProgressCallback = std::function<void(std::string_view stage, double fraction)>;

inline void report(const ProgressCallback& cb, std::string_view stage, double fraction) {
  if (cb) cb(stage, fraction);
}

}  // namespace texforge
