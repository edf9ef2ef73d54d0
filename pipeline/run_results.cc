#include "pipeline/run_results.h"

#include <unordered_map>

namespace lrod::pipeline {

results::RunResults ToRunResults(const PipelineResult& result, results::RunInfo info) {
  results::RunResults out;
  out.run = std::move(info);
  for (const KeptFrame& f : result.kept_frames) {
    out.frames.push_back({f.index, f.timestamp, f.sequence_id});
  }
  std::unordered_map<uint64_t, uint64_t> object_of_candidate;
  for (const discovery::ObjectModel& o : result.objects) {
    results::ObjectRecord record;
    record.id = o.id;
    record.candidate_ids = o.candidate_ids;
    record.partial_models = static_cast<uint32_t>(o.partial_model_ids.size());
    record.centroid = o.centroid.cast<double>();
    record.size = o.size.cast<double>();
    record.first_seen = o.first_seen;
    record.last_seen = o.last_seen;
    record.cloud.points = o.model.points;
    record.cloud.colors = o.model.colors;
    for (uint64_t id : o.candidate_ids) object_of_candidate[id] = o.id;
    out.objects.push_back(std::move(record));
  }
  for (const MemberCandidate& m : result.members) {
    results::CandidateRecord c;
    c.id = m.id;
    c.frame_index = m.frame_index;
    c.timestamp = m.timestamp;
    c.image_width = m.width;
    c.image_height = m.height;
    c.pixels = m.pixels;
    if (auto it = object_of_candidate.find(m.id); it != object_of_candidate.end()) {
      c.object_id = it->second;
    }
    out.candidates.push_back(std::move(c));
  }
  return out;
}

nlohmann::json RunSummaryJson(const PipelineResult& result) {
  nlohmann::json evaluations = nlohmann::json::object();
  for (const auto& [name, n] : result.local_counters.EvaluationsByName()) evaluations[name] = n;
  nlohmann::json global_evaluations = nlohmann::json::object();
  for (const auto& [name, n] : result.global_counters.EvaluationsByName()) global_evaluations[name] = n;
  return {{"dataset", result.dataset},
          {"frames_read", result.frames_read},
          {"frames_kept", result.frames_kept},
          {"sequences", result.sequences},
          {"candidates", result.candidates},
          {"partial_models", result.partial_models},
          {"objects", result.objects.size()},
          {"evaluations", evaluations},
          {"global_evaluations", global_evaluations},
          {"counters", {{"local", result.local_counters.ToJson()},
                        {"global", result.global_counters.ToJson()}}},
          {"seconds", {{"total", result.seconds.total},
                       {"candidates", result.seconds.candidates},
                       {"local", result.seconds.local},
                       {"local_csg", result.seconds.local_csg},
                       {"global", result.seconds.global}}}};
}

}  // namespace lrod::pipeline
