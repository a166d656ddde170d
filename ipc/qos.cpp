#include "ipc/qos.hpp"

#include <stdexcept>

#include "ipc/dds_error.hpp"

namespace respgate::ipc::qos {

namespace {

// A reliable write blocks at most this long when the writer's history is full (slow reader):
// the publisher must never be held up for long, a lost sample is counted instead.
constexpr dds_duration_t kMaxBlocking_ns = DDS_MSECS(1);
constexpr int32_t kSampleDepth = 32;
// Decisions: deadline and liveliness lease in frame periods.
// The deadline must be strictly shorter than the lease. Measured with 0.10.2: when the lease
// expires first (or at the same time), the instance goes not-alive and the reader never reports
// a deadline miss for it again; with the deadline first, misses fire every period from then
// on. So a silent writer is reported by deadline after 2 periods and by liveliness after 3.
constexpr int64_t kDecisionDeadlinePeriods = 2;
constexpr int64_t kDecisionLeasePeriods = 3;
static_assert(kDecisionDeadlinePeriods < kDecisionLeasePeriods);

QosPtr make_qos() {
  QosPtr q(dds_create_qos());
  if (!q) throw DdsError("dds_create_qos", DDS_RETCODE_OUT_OF_RESOURCES);  // its only failure: no memory
  return q;
}

// Reliable, keep-last depth. Readers ignore max_blocking_time.
QosPtr reliable_keep_last(int32_t depth) {
  QosPtr q = make_qos();
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, kMaxBlocking_ns);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

// Transient-local: what a late joiner receives is decided by the durability-service history,
// not by the writer history, so set it explicitly to the newest sample per instance (room).
void transient_local_newest(dds_qos_t* q) {
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_durability_service(q, 0, DDS_HISTORY_KEEP_LAST, 1, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED);
}

dds_duration_t periods(std::chrono::nanoseconds frame_period, int64_t n) {
  if (frame_period.count() <= 0) throw std::invalid_argument("frame period must be positive");
  return static_cast<dds_duration_t>(frame_period.count()) * n;
}

QosPtr decision(std::chrono::nanoseconds frame_period) {
  QosPtr q = reliable_keep_last(1);
  transient_local_newest(q.get());
  dds_qset_deadline(q.get(), periods(frame_period, kDecisionDeadlinePeriods));
  // MANUAL_BY_TOPIC: only a write or assert_liveliness by the decision writer itself keeps it
  // alive, so a daemon whose gate thread hangs is seen as lost even if its process lives on.
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_MANUAL_BY_TOPIC, periods(frame_period, kDecisionLeasePeriods));
  return q;
}

QosPtr status() {
  QosPtr q = reliable_keep_last(1);
  transient_local_newest(q.get());
  return q;
}

QosPtr sample() {
  QosPtr q = reliable_keep_last(kSampleDepth);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  return q;
}

// Commands: what one issuer (one instance: room + issuer) may have waiting in the daemon's
// reader, and how many issuers at once. Reader samples are bounded by both: a flood overwrites
// its own issuer's oldest commands and never takes memory or room from another issuer. The
// sample limit is exactly depth x instances, so it is never what rejects a sample: a rejected
// reliable sample makes Cyclone retry its delivery, holding up every other command behind it.
constexpr dds_duration_t kCommandMaxBlocking_ns = DDS_MSECS(100);
// A reader that rejects a sample stalls Cyclone's delivery of user data to every reader of the
// daemon (the Disarm topic's too) while the sample is retried: the issuer limit is set high
// enough that only tens of thousands of live issuers reach it (4 x 65536 samples of about
// 300 bytes: some 80 MB at most), and an operator needs 4 waiting commands at most.
constexpr int32_t kCommandDepth = 4;
constexpr int32_t kCommandMaxIssuers = 65536;
constexpr int32_t kCommandAckDepth = 16;

QosPtr command(bool reader) {
  QosPtr q = make_qos();
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, kCommandMaxBlocking_ns);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kCommandDepth);
  if (reader) dds_qset_resource_limits(q.get(), kCommandDepth * kCommandMaxIssuers, kCommandMaxIssuers, kCommandDepth);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  // Per writer, samples in the order written (the default, stated).
  dds_qset_destination_order(q.get(), DDS_DESTINATIONORDER_BY_RECEPTION_TIMESTAMP);
  return q;
}

// Disarms: one instance (a keyless topic), keep-last. A reader never rejects a sample (the
// newest push out the oldest), so a writer is never held up and nothing waits behind a flood;
// the daemon takes them as they come, and any one of them disarms.
constexpr int32_t kDisarmDepth = 64;

QosPtr disarm() {
  QosPtr q = make_qos();
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, kCommandMaxBlocking_ns);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kDisarmDepth);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  return q;
}

QosPtr command_ack() {
  QosPtr q = reliable_keep_last(kCommandAckDepth);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  return q;
}

}  // namespace

QosPtr partition(const std::string& name) {
  QosPtr q = make_qos();
  dds_qset_partition1(q.get(), name.c_str());
  return q;
}

QosPtr decision_writer(std::chrono::nanoseconds frame_period) { return decision(frame_period); }
QosPtr decision_reader(std::chrono::nanoseconds frame_period) { return decision(frame_period); }
QosPtr decision_monitor_reader() { return decision(kMonitorMaxFramePeriod); }

QosPtr sample_writer() { return sample(); }
QosPtr sample_reader() { return sample(); }

QosPtr status_writer() { return status(); }
QosPtr status_reader() { return status(); }

QosPtr command_writer() { return command(false); }
QosPtr command_reader() { return command(true); }
QosPtr disarm_writer() { return disarm(); }
QosPtr disarm_reader() { return disarm(); }
QosPtr command_ack_writer() { return command_ack(); }
QosPtr command_ack_reader() { return command_ack(); }

}  // namespace respgate::ipc::qos
