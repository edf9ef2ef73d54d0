#include "coordinator/records.h"

#include <set>
#include <tuple>

#include "proto/convert.h"

namespace lrod::coordinator {

void ToProto(const discovery::MotionSequencer::State& state, v1::SequencerState* out) {
  out->set_frames_pushed(state.frames_pushed);
  out->set_frames_kept(state.frames_kept);
  out->set_last_timestamp(state.last_timestamp);
  wire::ToProto(state.last_kept_pose, out->mutable_last_kept_pose());
  out->set_last_kept_timestamp(state.last_kept_timestamp);
  out->set_sequence_id(state.sequence_id);
  out->set_kept_in_sequence(state.kept_in_sequence);
  out->set_break_requested(state.break_requested);
}

discovery::MotionSequencer::State FromProto(const v1::SequencerState& state) {
  discovery::MotionSequencer::State s;
  s.frames_pushed = state.frames_pushed();
  s.frames_kept = state.frames_kept();
  s.last_timestamp = state.last_timestamp();
  if (state.has_last_kept_pose()) {
    absl::StatusOr<Eigen::Isometry3d> pose = wire::FromProto(state.last_kept_pose());
    // An unreadable pose makes Restore() refuse the state (non-finite).
    if (pose.ok()) {
      s.last_kept_pose = *pose;
    } else {
      s.last_kept_pose.matrix().setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  s.last_kept_timestamp = state.last_kept_timestamp();
  s.sequence_id = state.sequence_id();
  s.kept_in_sequence = state.kept_in_sequence();
  s.break_requested = state.break_requested();
  return s;
}

void AssignObjectId(uint64_t object_id, v1::ObjectRecord& record) {
  record.set_object_id(object_id);
  record.mutable_summary()->set_object_id(object_id);
}

v1::ObjectRecord ToObjectRecord(const discovery::ObjectModel& object, uint64_t object_id, uint64_t job_id,
                                const std::map<uint64_t, const discovery::PartialModel*>& partial_by_id,
                                const std::map<uint64_t, std::string>& stream_of_partial) {
  v1::ObjectRecord r;
  r.set_job_id(job_id);
  for (uint64_t id : object.partial_model_ids) r.add_partial_model_ids(id);
  for (uint64_t id : object.candidate_ids) r.add_candidate_ids(id);

  AssignObjectId(object_id, r);
  v1::ObjectSummary& s = *r.mutable_summary();
  s.set_job_id(job_id);
  for (int i = 0; i < 3; ++i) s.add_centroid(object.centroid[i]);
  for (int i = 0; i < 3; ++i) s.add_size(object.size[i]);
  double sum[3] = {0, 0, 0};
  for (const auto& c : object.model.colors) {
    for (int i = 0; i < 3; ++i) sum[i] += c[i];
  }
  const double n = std::max<size_t>(1, object.model.colors.size());
  for (int i = 0; i < 3; ++i) s.add_color(static_cast<uint32_t>(std::lround(sum[i] / n)));
  s.set_candidates(object.candidate_ids.size());
  s.set_partial_models(object.partial_model_ids.size());
  s.set_first_seen(object.first_seen);
  s.set_last_seen(object.last_seen);
  s.set_points(object.model.points.size());

  // One sighting per (stream, sequence), in time order.
  std::map<std::tuple<std::string, uint64_t>, v1::Sighting> sightings;
  std::set<std::string> streams;
  for (uint64_t id : object.partial_model_ids) {
    auto pm = partial_by_id.find(id);
    if (pm == partial_by_id.end()) continue;
    auto st = stream_of_partial.find(id);
    const std::string stream = st == stream_of_partial.end() ? "" : st->second;
    streams.insert(stream);
    v1::Sighting& sg = sightings[{stream, pm->second->sequence_id}];
    if (sg.candidates() == 0) {
      sg.set_stream(stream);
      sg.set_sequence_id(pm->second->sequence_id);
      sg.set_first_seen(pm->second->first_seen);
      sg.set_last_seen(pm->second->last_seen);
    }
    sg.set_first_seen(std::min(sg.first_seen(), pm->second->first_seen));
    sg.set_last_seen(std::max(sg.last_seen(), pm->second->last_seen));
    sg.set_candidates(sg.candidates() + pm->second->candidate_ids.size());
  }
  for (const auto& stream : streams) s.add_streams(stream);
  std::vector<v1::Sighting> ordered;
  for (auto& [k, sg] : sightings) ordered.push_back(sg);
  std::sort(ordered.begin(), ordered.end(), [](const v1::Sighting& a, const v1::Sighting& b) {
    return std::make_tuple(a.first_seen(), a.stream(), a.sequence_id()) <
           std::make_tuple(b.first_seen(), b.stream(), b.sequence_id());
  });
  for (auto& sg : ordered) *r.add_sightings() = std::move(sg);
  return r;
}

}  // namespace lrod::coordinator
