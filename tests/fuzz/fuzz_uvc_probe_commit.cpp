// libFuzzer target of the UVC probe/commit block (drivers/usb/uvc_probe_commit.hpp): the bytes a
// hostile or broken camera could answer to GET_CUR VS_PROBE_CONTROL. Byte 0 chooses the camera's
// UVC version (1.0, 1.1 or 1.5: a 26-, 34- or 48-byte block); the rest is its answer, handed back
// with its own length. Checked on every input, beyond the sanitizers: decoding then encoding
// gives back the answer's bytes, and the negotiation commits only an answer that keeps the
// format and frame asked for, an interval the frame offers, a large enough frame and a payload
// size above 0, and commits exactly that answer; a refusal always says why.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "drivers/usb/uvc_probe_commit.hpp"

using namespace respgate::uvc;

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

struct FuzzedCamera : UvcControlChannel {
  std::span<const std::uint8_t> answer;
  std::vector<std::uint8_t> committed;
  int commits = 0;
  int control_transfer(std::uint8_t, std::uint8_t request, std::uint16_t value, std::uint16_t,
                       std::span<std::uint8_t> data, unsigned) override {
    if (request == kUvcGetCur) {
      const std::size_t n = std::min(answer.size(), data.size());
      std::copy_n(answer.begin(), n, data.begin());
      return static_cast<int>(n);
    }
    if (value == kUvcVsCommitControl << 8) {
      ++commits;
      committed.assign(data.begin(), data.end());
    }
    return static_cast<int>(data.size());
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static constexpr std::uint16_t kVersions[] = {0x0100, 0x0110, 0x0150};
  const std::uint16_t bcd_uvc = kVersions[data[0] % 3];
  const std::span<const std::uint8_t> answer(data + 1, size - 1);

  UvcProbeCommitBlock decoded;
  const bool decoded_ok = decode_uvc_probe_commit(answer, decoded);
  require(decoded_ok == (answer.size() >= kUvcProbeLength10Bytes));
  if (decoded_ok) {
    const std::size_t length = answer.size() >= kUvcProbeLength15Bytes   ? kUvcProbeLength15Bytes
                               : answer.size() >= kUvcProbeLength11Bytes ? kUvcProbeLength11Bytes
                                                                         : kUvcProbeLength10Bytes;
    std::vector<std::uint8_t> again(length, 0);
    require(encode_uvc_probe_commit(decoded, again));
    require(std::equal(again.begin(), again.end(), answer.begin()));
  }

  UvcStreamSelection selection;
  selection.format_index = 1;
  selection.frame_index = 7;
  selection.frame_interval_100ns = 333333;
  selection.frame.frame_index = 7;
  selection.frame.width_px = 848;
  selection.frame.height_px = 480;
  selection.frame.discrete_intervals_100ns = {111111, 166666, 333333, 666666, 1666665};
  const std::size_t frame_bytes = 848 * 480 * 2;
  FuzzedCamera camera;
  camera.answer = answer;
  const UvcNegotiation n = negotiate_uvc_stream(camera, 1, bcd_uvc, selection, frame_bytes);
  if (n.ok()) {
    require(camera.commits == 1);
    require(n.committed.format_index == 1 && n.committed.frame_index == 7);
    require(uvc_frame_offers_interval(selection.frame, n.committed.frame_interval_100ns));
    require(n.committed.max_video_frame_bytes >= frame_bytes && n.committed.max_payload_transfer_bytes > 0);
    require(camera.committed.size() == uvc_probe_commit_length_bytes(bcd_uvc));
    require(std::equal(camera.committed.begin(), camera.committed.end(), answer.begin()));
  } else {
    require(camera.commits == 0);
    require(!n.message.empty());
  }
  return 0;
}
