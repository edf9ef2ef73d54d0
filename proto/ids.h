#pragma once
// Ids of frames and sequences inside a job. A job may span several streams, each numbering its
// frames and sequences from 0; stream k of the job (TaskAssignment.stream_ordinal) is offset
// so that candidate ids ((frame << 12) | k) and partial-model ids ((sequence << 16) | k) stay
// unique in the job, and the same whichever worker runs a task. Stream 0 keeps its numbers,
// so a one-stream job numbers everything as `lrod run`'s pipeline does.

#include <cstdint>

namespace lrod::wire {

inline constexpr int kStreamFrameShift = 40;     // up to 2^40 frames per stream
inline constexpr int kStreamSequenceShift = 32;  // up to 2^32 sequences per stream

inline uint64_t JobFrameId(uint32_t stream_ordinal, uint64_t index) {
  return (static_cast<uint64_t>(stream_ordinal) << kStreamFrameShift) + index;
}
inline uint64_t JobSequenceId(uint32_t stream_ordinal, uint64_t sequence) {
  return (static_cast<uint64_t>(stream_ordinal) << kStreamSequenceShift) + sequence;
}

}  // namespace lrod::wire
