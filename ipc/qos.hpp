#pragma once
// Every QoS of respgate, in one place (qos.cpp). Writers and readers of one topic must be
// created from the matching pair below so that they are guaranteed to match.
#include <dds/dds.h>

#include <chrono>
#include <memory>
#include <string>

namespace respgate::ipc {

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

namespace qos {

// Publisher and subscriber QoS of a Participant: the one partition `name` (ipc/partition.hpp).
QosPtr partition(const std::string& name);

// GatingDecision: reliable (max blocking 1 ms), keep-last 1 per room, transient-local (a late
// LINAC client gets the newest decision at once), deadline 2 frame periods, MANUAL_BY_TOPIC
// liveliness with a lease of 3 frame periods: a reader sees a silent daemon as a deadline miss
// after 2 frames and as not-alive after 3 (the deadline must be the shorter one, see qos.cpp).
// frame_period must be positive (std::invalid_argument otherwise).
QosPtr decision_writer(std::chrono::nanoseconds frame_period);
// Requests exactly what decision_writer offers (same deadline, same liveliness kind and lease).
QosPtr decision_reader(std::chrono::nanoseconds frame_period);
// For tools that do not know the daemon's frame rate (respgatectl monitor): matches every
// decision writer with a frame period up to kMonitorMaxFramePeriod (a reader requesting a longer
// deadline and lease than offered still matches). Its own deadline status is then that slow;
// the writer's liveliness loss is still reported after the writer's lease.
inline constexpr std::chrono::seconds kMonitorMaxFramePeriod{1};
QosPtr decision_monitor_reader();

// RespiratorySample (monitors, recorders): reliable, keep-last 32, volatile.
QosPtr sample_writer();
QosPtr sample_reader();

// DaemonStatus: reliable, keep-last 1 per room, transient-local (`respgatectl status` sees the
// newest status as soon as it joins).
QosPtr status_writer();
QosPtr status_reader();

// Command: reliable, keep-last 4 per (room, issuer) instance, volatile. The reader holds at
// most 65536 issuers' instances and 4 x 65536 samples (bounded memory under any flood; a burst
// of one issuer beyond 4 before the daemon takes them overwrites that issuer's oldest). Each
// issuer's commands arrive in the order it wrote them. The writer blocks at most 100 ms.
// Volatile: a command written before the daemon's reader matched is not delivered (the
// sender waits for the match first, see respgatectl).
QosPtr command_writer();
QosPtr command_reader();
// Disarms (their own keyless topic): reliable, keep-last 64, volatile; a reader never rejects
// a sample, so a flood of commands or disarms holds no disarm up.
QosPtr disarm_writer();
QosPtr disarm_reader();
// CommandAck: reliable, keep-last 16 per (room, issuer) instance, volatile: an issuer's burst
// of acks is not overwritten before it takes them.
QosPtr command_ack_writer();
QosPtr command_ack_reader();

}  // namespace qos
}  // namespace respgate::ipc
