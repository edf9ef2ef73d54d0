#pragma once
// `lrod objects`: what both of its sources (a coordinator, a local results folder) share, so
// that a filter means the same and an object prints the same whichever answers.

#include <array>
#include <string>

#include <nlohmann/json.hpp>

#include "absl/status/statusor.h"
#include "proto/lrod.pb.h"
#include "results/results.h"

namespace lrod::client {

// A results-folder object as the coordinator describes one: id, centroid, size, candidates,
// partial models, first / last seen; colour (rounded mean RGB) and points when the cloud was
// loaded. No job id or streams: a results folder does not record them.
v1::ObjectSummary ToObjectSummary(const results::ObjectRecord& object);

// The JSON of an object, the same in both modes: id, centroid [3], size [3], candidates,
// partial_models, first_seen, last_seen, and when known color [3], job_id, streams.
nlohmann::json ObjectSummaryJson(const v1::ObjectSummary& object);

// "R,G,B" (0-255 each) or a colour name: red green blue yellow white black gray (grey) orange
// purple brown. INVALID_ARGUMENT naming `flag` otherwise.
absl::StatusOr<std::array<uint32_t, 3>> ParseColor(const std::string& text,
                                                   const std::string& flag = "--color");
// The RGB a colour name stands for; false for an unknown name.
bool NamedColor(const std::string& name, std::array<uint32_t, 3>* rgb);

// "X0,Y0,Z0,X1,Y1,Z1": two corners of a world-frame box (metres), each minimum <= maximum.
// INVALID_ARGUMENT naming `flag` otherwise.
absl::StatusOr<std::array<double, 6>> ParseBox(const std::string& text,
                                               const std::string& flag = "--box");

}  // namespace lrod::client
