#pragma once
// The meaning of v1::ObjectFilter (proto/lrod.proto, ListObjects), in one place: the coordinator
// filters its stored objects with it and `lrod objects list --data-dir` filters a results
// folder with it, so both answer the same question the same way.

#include "absl/status/status.h"
#include "proto/lrod.pb.h"

namespace lrod::wire {

// Colour tolerance used when a filter sets `color` and leaves `color_tolerance` at 0.
inline constexpr double kDefaultColorTolerance = 60.0;

// OK, or INVALID_ARGUMENT naming the field: `box_min` / `box_max` must both be empty or both
// hold 3 finite numbers with box_min[i] <= box_max[i]; `color` empty or 3 numbers 0-255;
// `color_tolerance` finite, >= 0, and only with `color`; `min_size` / `max_size` finite and
// >= 0 with min_size <= max_size; `seen_after` / `seen_before` finite. (seen_after may exceed
// seen_before: an object first seen before t0 and last seen after t1 > t0 matches both.)
absl::Status ValidateObjectFilter(const v1::ObjectFilter& filter);

// Whether `object` passes every condition `filter` sets (a valid filter; unset = any):
//   stream       one of object.streams;
//   job_id       equals object.job_id (0 = any);
//   seen_after   object.last_seen >= seen_after   (the object was still seen at or after it);
//   seen_before  object.first_seen <= seen_before (it was already seen at or before it);
//   min_size     the longest side of object.size >= min_size;
//   max_size     the longest side of object.size <= max_size;
//   color        the Euclidean RGB distance from object.color <= color_tolerance
//                (kDefaultColorTolerance when 0); an object without a colour does not match;
//   box_min/max  the centroid lies in the closed box; an object without a centroid does not.
bool ObjectMatches(const v1::ObjectSummary& object, const v1::ObjectFilter& filter);

}  // namespace lrod::wire
