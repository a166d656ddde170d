// decision-trace: logs every GatingDecision this host receives, one line each, with the
// receive time on this host's CLOCK_MONOTONIC, so that the fault test knows at every moment
// which decision the beam permit of respgate-linac (on the same host) was based on.
//   decision-trace --room ID --out FILE [--duration S]
// Line: recv_ns writer seq frame_seq capture_ns decision_ns enable hold qualified_since signal lower upper
#include <csignal>
#include <cstdio>
#include <ctime>
#include <string>

#include <CLI/CLI.hpp>

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
// Where the ipc layer puts each room's topics in a DDS partition of its own (the per-room grants
// of DDS Security), the trace joins the room's partition, as respgate-linac does.
#if __has_include("ipc/partition.hpp")
#include "ipc/partition.hpp"
#define RESPGATE_TRACE_ROOM_PARTITION 1
#endif

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

long long monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<long long>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace respgate;
  CLI::App app{"decision-trace: every GatingDecision of a room with its receive time"};
  std::string room = "room1", out_path;
  double duration_s = 0.0;
  app.add_option("--room", room, "treatment room")->capture_default_str();
  app.add_option("--out", out_path, "trace file (appended)")->required();
  app.add_option("--duration", duration_s, "stop after this many seconds (0: until SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::FILE* out = std::fopen(out_path.c_str(), "a");
  if (out == nullptr) {
    std::perror(out_path.c_str());
    return 2;
  }
  try {
#ifdef RESPGATE_TRACE_ROOM_PARTITION
    ipc::Participant participant(ipc::Partition::room(room));
#else
    ipc::Participant participant;
#endif
    // The monitor's QoS (it matches any daemon), but a deep history: every decision is logged,
    // also when several arrive at once (after a partition heals), which keep-last 1 would merge.
    auto qos = ipc::qos::decision_monitor_reader();
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 256);
    ipc::Reader<respgate_v1_GatingDecision> decisions(participant, qos.get());
    const long long start = monotonic_ns();
    while (!g_stop && (duration_s <= 0 || static_cast<double>(monotonic_ns() - start) * 1e-9 < duration_s)) {
      decisions.take_each(
          std::chrono::milliseconds(20), [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t& info) {
            if (ipc::bounded_view(d.room_id) != room) return;
            std::fprintf(out, "%lld %llu %llu %llu %lld %lld %d %u %llu %.4f %.4f %.4f\n", monotonic_ns(),
                         static_cast<unsigned long long>(info.publication_handle),
                         static_cast<unsigned long long>(d.decision_seq), static_cast<unsigned long long>(d.frame_seq),
                         static_cast<long long>(d.capture_ns), static_cast<long long>(d.decision_ns),
                         d.beam_enable ? 1 : 0, static_cast<unsigned>(d.hold_reasons),
                         static_cast<unsigned long long>(d.qualified_since_seq), static_cast<double>(d.gating_signal),
                         static_cast<double>(d.window_lower), static_cast<double>(d.window_upper));
          });
      std::fflush(out);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "decision-trace: %s\n", e.what());
    return 2;
  }
  std::fclose(out);
  return 0;
}
