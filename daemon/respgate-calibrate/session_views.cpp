#include "daemon/respgate-calibrate/session_views.hpp"

#include <chrono>
#include <exception>

#include "drivers/replay/replay_source.hpp"

namespace respgate {

std::optional<SessionViews> read_session_views(const std::string& path, const std::set<std::uint64_t>& frames,
                                               std::string& error) {
  SessionViews out;
  std::set<std::uint64_t> missing = frames;
  try {
    ReplaySource source(ReplayOptions{path, /*realtime_pacing=*/false, /*loops=*/1});
    out.header_camera = source.intrinsics();
    Frame frame;
    frame.resize(source.intrinsics().width, source.intrinsics().height);
    for (;;) {
      const ReadStatus status = source.read(frame, std::chrono::seconds(1));
      if (status == ReadStatus::kEnd) break;
      if (status != ReadStatus::kFrame) continue;  // a damaged record: skipped, listed in issues()
      if (!frames.empty() && !frames.contains(frame.seq)) continue;
      missing.erase(frame.seq);
      out.views.push_back({"frame " + std::to_string(frame.seq), frame.width, frame.height, frame.amplitude});
      if (!frames.empty() && missing.empty()) break;
    }
  } catch (const std::exception& e) {
    error = e.what();
    return std::nullopt;
  }
  if (!missing.empty()) {
    error = path + ": no frame " + std::to_string(*missing.begin()) + " in the session" +
            (missing.size() > 1 ? " (and " + std::to_string(missing.size() - 1) + " more of those asked for)" : "");
    return std::nullopt;
  }
  if (out.views.empty()) {
    error = path + ": no frames in the session";
    return std::nullopt;
  }
  return out;
}

}  // namespace respgate
