#pragma once
/// `quadsmc swap VARIANT`: a swap transaction against a running launch.
#include <cstdint>
#include <string>

namespace quadsmc::app {

struct SwapArgs {
  std::string variant;
  std::int64_t at_step{-1};  // -1: as soon as possible
  double timeout_s{5.0};
  std::string tag;           // the launch's discovery tag (empty: CYCLONEDDS_URI)
  std::int32_t domain{0};
  std::int32_t vehicle{1};
};

/// Exit codes: 0 done, 1 refused (the reason is printed), 2 bad arguments, 3 no answer in time.
int Swap(const SwapArgs& args);

}  // namespace quadsmc::app
