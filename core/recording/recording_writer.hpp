#pragma once
// Encodes a session recording (recording_format.hpp) into bytes. Each function appends one
// whole unit (the file header, or one record with its CRC) to a caller-owned byte vector; a
// caller that reuses the vector (clear() keeps the capacity) allocates nothing once it has
// grown to the largest record. Writing the bytes out is the caller's (daemon/ recorder).
// What the default ReaderLimits would refuse (an image outside 1x1 .. 4096x4096, buffers not
// width*height, more than 256 truth values, JSON over 1 MiB, a header with a non-finite number)
// comes from the source, so it is not a programming error: the function returns false with
// error naming the record and the problem, and out is unchanged. Only the refusal allocates
// (its message). append_record writes anything (tests of readers).
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/camera/frame.hpp"
#include "core/camera/raw_phase_frame.hpp"
#include "core/recording/recording_format.hpp"

namespace respgate::recording {

using Bytes = std::vector<std::uint8_t>;

[[nodiscard]] bool append_file_header(Bytes& out, const SessionHeader& header, std::string& error);
// FRAME with t_ns = frame.capture_ns.
[[nodiscard]] bool append_frame(Bytes& out, const Frame& frame, std::string& error);
// TRUTH of frame.seq with frame.truth[0 .. truth_count), t_ns = frame.capture_ns.
[[nodiscard]] bool append_truth(Bytes& out, const Frame& frame, std::string& error);
[[nodiscard]] bool append_truth(Bytes& out, std::uint64_t seq, std::int64_t t_ns, const float* values,
                                std::uint32_t count, std::string& error);
[[nodiscard]] bool append_event(Bytes& out, std::int64_t t_ns, std::string_view json, std::string& error);
[[nodiscard]] bool append_signals(Bytes& out, std::int64_t t_ns, std::string_view json, std::string& error);
[[nodiscard]] bool append_raw_phase(Bytes& out, const RawPhaseFrame& raw, std::string& error);
// Any record type (also unknown ones, for tests of readers): header, payload, CRC. A payload
// of payload_len > 0 bytes must be given (std::invalid_argument otherwise: a precondition).
void append_record(Bytes& out, std::uint16_t type, std::uint16_t flags, std::int64_t t_ns, const std::uint8_t* payload,
                   std::uint32_t payload_len);

}  // namespace respgate::recording
