// Benchmark: end-to-end latency of the real daemon. Starts respgated on the simulated phantom
// (200x200 unless told otherwise) at each frame rate, subscribes to its GatingDecision on
// this host, and prints for every decision made on a frame:
//   capture -> written:  the frame's capture time to the publisher's decision_ns, stamped
//                        just before the sample is written to DDS;
//   capture -> heard:    the frame's capture time to the moment a listener of this
//                        subscriber sees it, on Cyclone's receive thread (a client that
//                        acts in the listener, as a LINAC interface may);
//   capture -> received: the frame's capture time to the moment this subscriber's own
//                        thread takes it from a waitset (one wake-up more);
// as a histogram with p50, p99 and max; then the daemon's own figure (DaemonStatus
// capture_to_publish_p99_us: capture to after the write returned, p99 of the last minute).
// Not a test: timings on a shared host are noisy; this prints figures, it asserts nothing.
// Both clocks are CLOCK_MONOTONIC of this host. Run it inside the loopback namespace
// (README, "Latency").
//   bench_decision_latency [frames_per_rate=10000] [rates_hz=20,100] [width=200] [height=200]
#include <algorithm>
#include <atomic>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "tests/integration/daemon_process.hpp"

using namespace respgate;

namespace {

constexpr int kWarmupFrames = 40;  // the first frames see the participant's discovery

struct Run {
  std::vector<std::int64_t> written_ns, heard_ns, received_ns;
  float daemon_p99_us = 0.0f;
  float processing_p50_us = 0.0f, processing_max_us = 0.0f;  // of the last status: the pipeline's share
};

// What the listener saw, written on Cyclone's receive thread and read after the run.
struct HeardLog {
  std::vector<std::int64_t> capture_to_heard_ns;  // sized before the reader exists
  std::atomic<std::size_t> count{0};
  std::uint64_t last_frame_seq = 0;
  int seen = 0;
};

void on_decision_heard(dds_entity_t reader, void* arg) {
  auto& log = *static_cast<HeardLog*>(arg);
  const std::int64_t now = test::now_ns();
  void* samples[8] = {};
  dds_sample_info_t infos[8];
  const dds_return_t n = dds_take(reader, samples, infos, 8, 8);
  for (dds_return_t i = 0; i < n; ++i) {
    const auto& d = *static_cast<const respgate_v1_GatingDecision*>(samples[i]);
    if (!infos[i].valid_data || d.frame_seq == log.last_frame_seq) continue;
    log.last_frame_seq = d.frame_seq;
    const std::size_t k = log.count.load(std::memory_order_relaxed);
    if (++log.seen <= kWarmupFrames || k >= log.capture_to_heard_ns.size()) continue;
    log.capture_to_heard_ns[k] = now - d.capture_ns;
    log.count.store(k + 1, std::memory_order_release);
  }
  if (n > 0) dds_return_loan(reader, samples, n);
}

std::int64_t percentile_ns(std::vector<std::int64_t> v, double q) {
  if (v.empty()) return 0;
  const std::size_t rank = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(rank), v.end());
  return v[rank];
}

void print_histogram(const char* what, const std::vector<std::int64_t>& v) {
  static constexpr double kEdges_ms[] = {0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0};
  constexpr std::size_t kBins = std::size(kEdges_ms) + 1;
  std::size_t counts[kBins] = {};
  for (const std::int64_t ns : v) {
    const double ms = static_cast<double>(ns) * 1e-6;
    std::size_t b = 0;
    while (b < std::size(kEdges_ms) && ms >= kEdges_ms[b]) ++b;
    ++counts[b];
  }
  std::printf("  %s: %zu decisions, p50 %.3f ms, p99 %.3f ms, max %.3f ms\n", what, v.size(),
              static_cast<double>(percentile_ns(v, 0.50)) * 1e-6, static_cast<double>(percentile_ns(v, 0.99)) * 1e-6,
              v.empty() ? 0.0 : static_cast<double>(*std::max_element(v.begin(), v.end())) * 1e-6);
  for (std::size_t b = 0; b < kBins; ++b) {
    char range[32];
    if (b == 0)
      std::snprintf(range, sizeof range, "< %g ms", kEdges_ms[0]);
    else if (b == kBins - 1)
      std::snprintf(range, sizeof range, ">= %g ms", kEdges_ms[b - 1]);
    else
      std::snprintf(range, sizeof range, "%g - %g ms", kEdges_ms[b - 1], kEdges_ms[b]);
    const std::size_t bar = v.empty() ? 0 : (counts[b] * 50 + v.size() - 1) / v.size();
    std::printf("    %-14s %7zu %s\n", range, counts[b], std::string(bar, '#').c_str());
  }
}

std::string daemon_config(const std::string& room, double rate_hz, int width, int height) {
  std::ostringstream c;
  c << "[daemon]\nroom_id = \"" << room << "\"\n"
    << "[sim]\nframe_rate_hz = " << rate_hz << "\nwidth = " << width << "\nheight = " << height << "\n";
  return c.str();
}

Run measure(double rate_hz, int frames, int width, int height, int domain) {
  const std::string room = "bench" + std::to_string(getpid());
  const std::string config_path = test::temp_path("latency.toml");
  test::write_file(config_path, daemon_config(room, rate_hz, width, height));
  ipc::Participant participant(ipc::Partition::room(room), static_cast<dds_domainid_t>(domain));
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / rate_hz));
  ipc::Reader<respgate_v1_GatingDecision> decisions(participant, ipc::qos::decision_reader(period).get());
  ipc::Reader<respgate_v1_DaemonStatus> statuses(participant, ipc::qos::status_reader().get());
  HeardLog heard;
  heard.capture_to_heard_ns.assign(static_cast<std::size_t>(frames), 0);
  dds_listener_t* listener = dds_create_listener(&heard);
  dds_lset_data_available(listener, on_decision_heard);
  ipc::Reader<respgate_v1_GatingDecision> heard_decisions(participant, ipc::qos::decision_reader(period).get(),
                                                          listener);
  dds_delete_listener(listener);  // the reader keeps its own copy
  const std::string log_path = test::temp_path("latency.log");
  test::ChildProcess daemon(
      {test::respgated_path(), "--config", config_path, "--arm-at-start", "--skip-duplicate-check"},
      {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, log_path);
  Run run;
  if (!daemon.started()) return run;
  const std::int64_t give_up_ns =
      test::now_ns() + static_cast<std::int64_t>((frames + 200) * 3e9 / rate_hz) + 30'000'000'000;
  int seen = 0;
  std::uint64_t last_frame_seq = 0;  // a decision without a new frame repeats its frame_seq
  while (static_cast<int>(run.received_ns.size()) < frames && test::now_ns() < give_up_ns && daemon.poll_exit() < 0) {
    decisions.take_each(std::chrono::milliseconds(100),
                        [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t& info) {
                          const std::int64_t now = test::now_ns();
                          if (!info.valid_data || d.frame_seq == last_frame_seq) return;
                          last_frame_seq = d.frame_seq;
                          if (++seen <= kWarmupFrames) return;
                          run.written_ns.push_back(d.decision_ns - d.capture_ns);
                          run.received_ns.push_back(now - d.capture_ns);
                        });
  }
  statuses.take_each(std::chrono::milliseconds(1500),
                     [&](const respgate_v1_DaemonStatus& s, const dds_sample_info_t& info) {
                       if (!info.valid_data || s.processing_max_us <= 0.0f) return;
                       run.daemon_p99_us = s.capture_to_publish_p99_us;
                       run.processing_p50_us = s.processing_p50_us;
                       run.processing_max_us = s.processing_max_us;
                     });
  daemon.signal(SIGTERM);
  daemon.wait_exit(std::chrono::seconds(10));
  const std::size_t heard_count = heard.count.load(std::memory_order_acquire);
  run.heard_ns.assign(heard.capture_to_heard_ns.begin(),
                      heard.capture_to_heard_ns.begin() + static_cast<std::ptrdiff_t>(heard_count));
  return run;
}

std::vector<double> parse_rates(const char* text) {
  std::vector<double> rates;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');) rates.push_back(std::atof(item.c_str()));
  return rates;
}

}  // namespace

int main(int argc, char** argv) {
  setenv("RESPGATE_BINARY_DIR", RESPGATE_BENCH_BINARY_DIR, 0);  // where respgated is (daemon_process.hpp)
  const int frames = argc > 1 ? std::atoi(argv[1]) : 10'000;
  const std::vector<double> rates = parse_rates(argc > 2 ? argv[2] : "20,100");
  const int width = argc > 3 ? std::atoi(argv[3]) : 200;
  const int height = argc > 4 ? std::atoi(argv[4]) : 200;
  if (std::getenv("CYCLONEDDS_URI") == nullptr)
    std::fprintf(stderr, "CYCLONEDDS_URI is not set: DDS may leave loopback (see README, Latency)\n");
  const int domain = 150 + static_cast<int>(getpid() % 50);
  std::printf("respgated decision latency, %dx%d, %d frames per rate (after %d warm-up frames)\n", width, height,
              frames, kWarmupFrames);
  for (const double rate : rates) {
    const Run run = measure(rate, frames, width, height, domain);
    std::printf("%.0f Hz:\n", rate);
    print_histogram("capture -> written ", run.written_ns);
    print_histogram("capture -> heard   ", run.heard_ns);
    print_histogram("capture -> received", run.received_ns);
    std::printf(
        "  daemon's last DaemonStatus: capture_to_publish_p99_us (last minute) %.0f us; processing p50 %.0f us, "
        "max %.0f us (its last second)\n",
        static_cast<double>(run.daemon_p99_us), static_cast<double>(run.processing_p50_us),
        static_cast<double>(run.processing_max_us));
    std::fflush(stdout);  // one rate takes minutes: its figures as soon as they are known
  }
  return 0;
}
