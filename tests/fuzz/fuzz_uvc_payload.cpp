// libFuzzer target of the UVC payload parser and frame assembler (drivers/usb/): any byte
// stream cut into payloads (tests/fuzz/uvc_fuzz_input.hpp), with stalls and disconnects between
// them. Besides the sanitizers' checks it checks what the two promise:
// - a parsed payload's header and data lie inside the bytes given, and together are all of them;
// - a completed frame has exactly the format's byte count (never more), numbered in order, its
//   host times in the order they were given;
// - all completed frames together hold no more bytes than the valid payloads carried;
// - every payload is counted once (empty, invalid by status, still image, or taken), and every
//   frame begun is completed, dropped under one reason, or still in progress.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "drivers/usb/uvc_frame_assembler.hpp"
#include "drivers/usb/uvc_payload.hpp"
#include "tests/fuzz/uvc_fuzz_input.hpp"

using namespace respgate::uvc;

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_uvc_payload: %s\n", what);
  std::abort();
}
void check(bool ok, const char* what) {
  if (!ok) fail(what);
}

class CheckingSink final : public AssembledFrameSink {
 public:
  explicit CheckingSink(std::size_t frame_bytes) : frame_bytes_(frame_bytes) {}
  void on_frame(const AssembledFrame& frame) override {
    check(frame.bytes.size() == frame_bytes_, "completed frame without exactly the format's bytes");
    check(frame.sequence == frames, "completed frames out of sequence");
    check(frame.first_payload_host_ns <= frame.last_payload_host_ns, "frame's host times out of order");
    check(!frame.has_source_clock || (frame.source_clock_host_ns >= frame.first_payload_host_ns &&
                                      frame.source_clock_host_ns <= frame.last_payload_host_ns),
          "SCR stamped outside its frame's payloads");
    check(frame.source_clock.sof_counter < 2048, "SOF counter beyond 11 bits");
    volatile std::uint8_t touch = frame.bytes[frame.bytes.size() - 1];  // readable to the end (ASan)
    (void)touch;
    ++frames;
    bytes += frame.bytes.size();
  }
  std::uint64_t frames = 0;
  std::uint64_t bytes = 0;

 private:
  std::size_t frame_bytes_;
};

void check_parse(std::span<const std::uint8_t> payload, const UvcPayload& parsed) {
  if (!parsed.ok()) {
    check(parsed.data.empty() && parsed.header_extension.empty(), "a rejected payload hands out bytes");
    return;
  }
  const std::uint8_t* begin = payload.data();
  const std::uint8_t* end = begin + payload.size();
  check(parsed.header_length_bytes >= 2, "accepted a header shorter than 2 bytes");
  check(parsed.data.data() == begin + parsed.header_length_bytes, "data does not follow the header");
  check(parsed.data.data() + parsed.data.size() == end, "data does not end with the payload");
  check(parsed.header_extension.data() + parsed.header_extension.size() == parsed.data.data(),
        "header extension does not end where the data begins");
  check(uvc_standard_header_bytes(parsed.header_info) + parsed.header_extension.size() == parsed.header_length_bytes,
        "header fields and extension do not add up to bHeaderLength");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const UvcFrameFormat format = fuzz::format_from_byte(data[0]);
  const UvcHeaderPolicy policy = (data[0] & 0x80) ? UvcHeaderPolicy::kStrict : UvcHeaderPolicy::kAcceptExtension;
  CheckingSink sink(format.frame_bytes());
  UvcFrameAssembler assembler(format, sink, policy);

  std::uint64_t payloads = 0;
  std::uint64_t taken = 0;
  std::uint64_t taken_data_bytes = 0;
  std::int64_t host_ns = 0;
  std::size_t at = 1;
  while (at < size) {
    const std::uint8_t record = data[at++];
    if (record == fuzz::kTransportGapRecord) {
      assembler.on_transport_gap();
      continue;
    }
    if (record == fuzz::kDisconnectRecord) {
      assembler.on_disconnect();
      continue;
    }
    const std::size_t n = record < size - at ? record : size - at;
    const std::span<const std::uint8_t> payload(data + at, n);
    at += n;
    const UvcPayload parsed = parse_uvc_payload(payload, policy);
    check_parse(payload, parsed);
    host_ns += 125'000;
    check(assembler.on_payload(payload, host_ns) == parsed.status, "assembler and parser disagree");
    ++payloads;
    if (parsed.ok() && !parsed.still_image) {
      ++taken;
      taken_data_bytes += parsed.data.size();
    }
  }

  const UvcAssemblyCounters& c = assembler.counters();
  check(c.payloads == payloads, "payload count");
  check(c.invalid(UvcPayloadStatus::kOk) == 0, "a valid payload counted as invalid");
  check(c.payloads == c.empty_transfers + c.invalid_payloads_total() + c.still_image_payloads_ignored + taken,
        "payloads not each counted once");
  check(c.frames_completed == sink.frames, "completed count differs from the frames handed out");
  check(c.frames_begun == c.frames_completed + c.frames_dropped_total() + (assembler.frame_in_progress() ? 1 : 0),
        "frames begun do not add up to completed + dropped + in progress");
  check(c.frames_begun + c.payloads_discarded <= taken, "more frames begun than payloads taken");
  check(sink.bytes <= taken_data_bytes, "frames hold more bytes than the payloads carried");
  return 0;
}
