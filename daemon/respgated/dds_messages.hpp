#pragma once
// FrameResult (core) -> the IDL's wire types. Pure functions: no DDS calls, so testable.
#include <array>
#include <string>
#include <vector>

#include "core/pipeline/pipeline.hpp"
#include "respgate.h"

namespace respgate {

struct DecisionContext {
  std::string room_id;
  std::string gating_region;
  std::string gating_quantity;
  std::uint64_t decision_seq = 0;
  std::int64_t decision_ns = 0;
  std::int64_t decision_utc_ns = 0;
  std::uint64_t qualified_since_seq = 0;  // core/gating/qualification.hpp
};

respgate_v1_GatingDecision to_decision(const FrameResult& r, const DecisionContext& ctx);

// regions_storage backs the sample's bounded sequence (the sample points into it).
respgate_v1_RespiratorySample to_sample(const FrameResult& r, const std::string& room_id,
                                        const std::vector<std::string>& region_names, std::int64_t capture_utc_ns,
                                        std::array<respgate_v1_RegionSignal, kMaxRegions>& regions_storage);

}  // namespace respgate
