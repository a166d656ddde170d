// The command thread.
#include "daemon/respgated/command_loop.hpp"

#include <chrono>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <unordered_map>
#include <vector>

#include <spdlog/spdlog.h>

#include "daemon/respgated/command_record.hpp"
#include "daemon/respgated/realtime.hpp"
#include "drivers/clock.hpp"
#include "ipc/dds_error.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"

namespace respgate {

namespace {

// Acks are volatile: one written before the issuer's ack reader has matched ours is lost. The
// issuer saw our command reader before it wrote, but discovery runs both ways independently,
// so an ack waits (in a queue, never in the loop) until our ack writer sees a reader of the
// command's participant, at most this long; it is written then in any case.
constexpr std::int64_t kAckReaderWait_ns = 500'000'000;
constexpr std::size_t kMaxQueuedAcks = 4096;  // beyond: the oldest is written at once
constexpr std::size_t kMaxKnownWriters = 4096;
// Rate-limited commands are logged as one summary this often, never one by one.
constexpr std::int64_t kRateLimitReport_ns = 5'000'000'000;
constexpr std::size_t kDisarmLogLines = 20;         // per report period; the rest are counted
constexpr std::size_t kCommandBatch = 16;           // commands taken between two looks at the disarms
constexpr std::size_t kCommandBatchesPerPoll = 64;  // then the acks and outcomes are served
constexpr std::size_t kMaxReportedIssuers = 64;

struct GuidLess {
  bool operator()(const dds_guid_t& a, const dds_guid_t& b) const { return std::memcmp(a.v, b.v, sizeof a.v) < 0; }
};

struct Pending {
  std::string issuer;
  std::uint64_t command_id = 0;
  std::string description;
  dds_instance_handle_t publication = 0;  // the issuer's writer
  GateCommand command;
  bool urgent = false;
  bool from_disarm_topic = false;  // its writer is a Disarm writer
};

struct QueuedAck {
  respgate_v1_CommandAck ack;
  bool have_participant = false;
  dds_guid_t participant{};
  std::int64_t deadline_ns = 0;
};

template <std::size_t N>
void copy_text(char (&dst)[N], std::string_view src) {
  const std::size_t n = std::min(src.size(), N - 1);
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
}

class CommandServer {
 public:
  CommandServer(ipc::Participant& participant, CommandChannel& channel, SharedState& state,
                const CommandLoopOptions& options)
      : channel_(channel),
        state_(state),
        options_(options),
        reader_qos_(ipc::qos::command_reader()),
        disarm_qos_(ipc::qos::disarm_reader()),
        ack_qos_(ipc::qos::command_ack_writer()),
        reader_(participant, reader_qos_.get()),
        disarms_(participant, disarm_qos_.get()),
        acks_(participant, ack_qos_.get()),
        limiter_(options.context.rate_per_s, options.context.burst),
        last_state_(options.initial_state),
        next_report_ns_(monotonic_ns() + kRateLimitReport_ns) {
    reader_.wake_also_on(disarms_);
  }

  void poll(std::chrono::nanoseconds wait) {
    // Commands in batches with the disarms taken between them: a flood of commands never keeps
    // a disarm waiting longer than one batch.
    take_disarms();
    for (std::size_t batch = 0; batch < kCommandBatchesPerPoll; ++batch) {
      const std::size_t n = reader_.take_each(
          batch == 0 ? wait : std::chrono::nanoseconds::zero(),
          [&](const respgate_v1_Command& c, const dds_sample_info_t& info) { receive(c, info); }, kCommandBatch);
      take_disarms();
      if (n < kCommandBatch) break;
    }
    answer_outcomes();
    const std::int64_t now = monotonic_ns();
    flush_acks(now);
    if (now >= next_report_ns_) report(now);
  }

 private:
  void receive(const respgate_v1_Command& c, const dds_sample_info_t& info) {
    if (ipc::bounded_view(c.room_id) != options_.context.room_id) {
      state_.commands_other_room.fetch_add(1, std::memory_order_relaxed);
      return;  // another room's daemon answers it
    }
    state_.commands_received.fetch_add(1, std::memory_order_relaxed);
    const std::int64_t now = monotonic_ns();
    std::string issuer(ipc::bounded_view(c.issuer));
    if (!limiter_.allow(issuer, now)) {
      state_.commands_rate_limited.fetch_add(1, std::memory_order_relaxed);
      ++limited_total_;
      auto it = limited_.find(issuer);
      if (it != limited_.end())
        ++it->second;
      else if (limited_.size() < kMaxReportedIssuers)
        limited_.emplace(std::move(issuer), 1);
      else
        ++limited_others_;
      return;  // dropped unanswered: the issuer sends faster than any operator does
    }
    Pending p{std::move(issuer), c.command_id, describe_command(c), info.publication_handle, {}, false};
    spdlog::info("command {} from {}: {}", p.command_id, p.issuer, p.description);
    Validation v = validate_command(c, options_.context, history_);
    if (!v.valid) {
      refuse(p, v.reason, &c);
      return;
    }
    p.urgent = v.command.kind == CommandKind::kDisarm;
    std::size_t& outstanding = p.urgent ? urgent_pending_ : normal_pending_;
    const std::size_t depth = p.urgent ? kUrgentQueueDepth : kCommandQueueDepth;
    if (outstanding >= depth) answer_outcomes();  // processing may have taken some meanwhile
    if (outstanding >= depth) {                   // keeps the outcome ring from ever filling
      refuse(p, "busy: too many commands waiting to be applied", &c);
      return;
    }
    v.command.token = ++next_token_;
    v.command.queued_ns = now;
    const bool queued = p.urgent ? channel_.urgent.try_push(v.command) : channel_.commands.try_push(v.command);
    if (queued) state_.processing_wakeup.notify();  // applied before processing's next decision
    if (!queued) {                                  // cannot happen: outstanding counts what the ring holds
      refuse(p, "busy: command queue full", &c);
      return;
    }
    ++outstanding;
    p.command = v.command;
    pending_.emplace(v.command.token, std::move(p));
  }

  void take_disarms() {
    disarms_.take_each(std::chrono::nanoseconds::zero(),
                       [&](const respgate_v1_Disarm& d, const dds_sample_info_t& info) { receive_disarm(d, info); });
  }

  // A sample of the Disarm topic: it disarms this room, whatever its room_id (it arrived in
  // this room's partition), its issuer or its command_id say; no rate limit, no history.
  void receive_disarm(const respgate_v1_Disarm& d, const dds_sample_info_t& info) {
    state_.commands_received.fetch_add(1, std::memory_order_relaxed);
    const std::int64_t now = monotonic_ns();
    respgate_v1_Command c{};
    ipc::copy_bounded(c.room_id, options_.context.room_id);
    ipc::copy_bounded(c.issuer, ipc::bounded_view(d.issuer));
    c.command_id = d.command_id;
    ipc::copy_bounded(c.kind, "disarm");
    Pending p{std::string(ipc::bounded_view(c.issuer)),
              c.command_id,
              "disarm (Disarm topic)",
              info.publication_handle,
              {},
              true};
    p.from_disarm_topic = true;
    if (++disarms_this_period_ <= kDisarmLogLines) {
      spdlog::info(
          "command {} from {}: {}{}", p.command_id, p.issuer, p.description,
          ipc::bounded_view(d.room_id) == options_.context.room_id ? "" : " (names another room: disarms this one)");
    }
    if (urgent_pending_ >= kUrgentQueueDepth) answer_outcomes();
    if (urgent_pending_ >= kUrgentQueueDepth) {  // a disarm is waiting already: this one is answered with it
      publish(p, true, "coalesced with a disarm already waiting");
      return;
    }
    GateCommand g;
    g.kind = CommandKind::kDisarm;
    ipc::copy_bounded(g.issuer, p.issuer);
    g.command_id = c.command_id;
    g.token = ++next_token_;
    g.queued_ns = now;
    if (!channel_.urgent.try_push(g)) {  // cannot happen: urgent_pending_ counts what the ring holds
      publish(p, true, "coalesced with a disarm already waiting");
      return;
    }
    state_.processing_wakeup.notify();
    ++urgent_pending_;
    p.command = g;
    pending_.emplace(g.token, std::move(p));
  }

  void answer_outcomes() {
    CommandOutcome o;
    while (channel_.outcomes.try_pop(o)) answer(o);
  }

  void answer(const CommandOutcome& o) {
    const auto it = pending_.find(o.token);
    if (it == pending_.end()) return;  // cannot happen: every token is pending until answered
    const Pending p = std::move(it->second);
    pending_.erase(it);
    --(p.urgent ? urgent_pending_ : normal_pending_);
    last_state_ = o.state;
    if (o.refusal == ApplyRefusal::kNone) {
      state_.commands_accepted.fetch_add(1, std::memory_order_relaxed);
      spdlog::info(
          "command {} from {}: accepted ({}): armed {}, {} gating, window [{}, {}], phase [{}, {}], surrogate {}.{}",
          p.command_id, p.issuer, p.description, o.state.armed ? "yes" : "no", gate_mode_name(o.state.mode),
          o.state.window_lower, o.state.window_upper, o.state.phase_lower, o.state.phase_upper,
          region_name(o.state.region_index), gating_quantity_name(o.state.quantity));
      publish(p, true, "");
    } else {
      // Processing records its refusals itself; only the ack and the log here.
      const std::string reason = command_refusal_reason(p.command, o, options_.context.limits);
      state_.commands_refused.fetch_add(1, std::memory_order_relaxed);
      spdlog::warn("command {} from {}: refused ({}): {}", p.command_id, p.issuer, p.description, reason);
      publish(p, false, reason);
    }
  }

  // A refusal by this thread (processing never saw the command): log, record, ack.
  void refuse(const Pending& p, const std::string& reason, const respgate_v1_Command* c) {
    state_.commands_refused.fetch_add(1, std::memory_order_relaxed);
    spdlog::warn("command {} from {}: refused ({}): {}", p.command_id, p.issuer, p.description, reason);
    if (c != nullptr && options_.records != nullptr) record_refusal(*c, reason);
    publish(p, false, reason);
  }

  void record_refusal(const respgate_v1_Command& c, const std::string& reason) {
    CommandRecord r;
    copy_text(r.issuer, ipc::bounded_view(c.issuer));
    r.command_id = c.command_id;
    copy_text(r.kind, ipc::bounded_view(c.kind));
    r.lower = c.lower;
    r.upper = c.upper;
    copy_text(r.region, ipc::bounded_view(c.region));
    copy_text(r.quantity, ipc::bounded_view(c.quantity));
    copy_text(r.reason, reason);
    r.t_ns = monotonic_ns();
    r.state = last_state_;
    if (!options_.records->try_push(r)) state_.command_records_lost.fetch_add(1, std::memory_order_relaxed);
  }

  std::string region_name(int index) const {
    const auto& names = options_.context.region_names;
    return index >= 0 && static_cast<std::size_t>(index) < names.size() ? names[static_cast<std::size_t>(index)]
                                                                        : "region" + std::to_string(index);
  }

  void publish(const Pending& p, bool accepted, const std::string& reason) {
    QueuedAck q;
    respgate_v1_CommandAck& a = q.ack;
    ipc::copy_bounded(a.room_id, options_.context.room_id);
    ipc::copy_bounded(a.issuer, p.issuer);
    a.command_id = p.command_id;
    a.accepted = accepted;
    ipc::copy_bounded(a.reason, reason);
    a.armed = last_state_.armed;
    ipc::copy_bounded(a.mode, gate_mode_name(last_state_.mode));
    a.window_lower = last_state_.window_lower;
    a.window_upper = last_state_.window_upper;
    a.phase_lower = last_state_.phase_lower;
    a.phase_upper = last_state_.phase_upper;
    ipc::copy_bounded(a.gating_region, region_name(last_state_.region_index));
    ipc::copy_bounded(a.gating_quantity, gating_quantity_name(last_state_.quantity));
    a.breath_hold_lower = last_state_.breath_hold_lower;
    a.breath_hold_upper = last_state_.breath_hold_upper;
    a.breath_hold_reference_pending = last_state_.breath_hold_reference_pending;
    q.have_participant =
        participant_of(p.from_disarm_topic ? disarms_.get() : reader_.get(), p.publication, q.participant);
    q.deadline_ns = monotonic_ns() + kAckReaderWait_ns;
    if (acks_waiting_.size() >= kMaxQueuedAcks) {
      write_ack(acks_waiting_.front().ack);
      acks_waiting_.pop_front();
    }
    acks_waiting_.push_back(q);
  }

  // Writes every queued ack whose issuer can receive it now (or that waited long enough), in
  // the order they were answered.
  void flush_acks(std::int64_t now) {
    if (acks_waiting_.empty()) return;
    refresh_ack_readers();
    for (auto it = acks_waiting_.begin(); it != acks_waiting_.end();) {
      const bool ready = !it->have_participant || ack_readers_.count(it->participant) > 0 || now >= it->deadline_ns;
      if (!ready) {
        ++it;
        continue;
      }
      write_ack(it->ack);
      it = acks_waiting_.erase(it);
    }
  }

  void write_ack(respgate_v1_CommandAck& a) {
    a.ack_utc_ns = utc_ns();
    try {
      acks_.write(a);
      // One instance per issuer: unregistered at once, so that many issuers over a long run
      // do not accumulate writer instances (a reader keeps the sample it has received).
      static_cast<void>(dds_unregister_instance(acks_.get(), &a));
    } catch (const ipc::DdsError& e) {
      spdlog::error("publishing the ack of command {} from {}: {}", a.command_id,
                    std::string(ipc::bounded_view(a.issuer)), e.what());
    }
  }

  // The participant of a matched Command writer (remembered; false when it is gone already).
  bool participant_of(dds_entity_t reader, dds_instance_handle_t publication, dds_guid_t& out) {
    if (const auto it = writers_.find(publication); it != writers_.end()) {
      out = it->second;
      return true;
    }
    dds_builtintopic_endpoint_t* writer = dds_get_matched_publication_data(reader, publication);
    if (!writer) return false;
    out = writer->participant_key;
    dds_builtintopic_free_endpoint(writer);
    if (writers_.size() >= kMaxKnownWriters) writers_.clear();
    writers_.emplace(publication, out);
    return true;
  }

  // The participants of the ack readers matched with our ack writer, read again whenever the
  // matches have changed.
  void refresh_ack_readers() {
    dds_publication_matched_status_t st{};
    if (dds_get_publication_matched_status(acks_.get(), &st) != DDS_RETCODE_OK) return;
    if (st.total_count == ack_matches_seen_ && st.current_count == ack_readers_count_) return;
    ack_matches_seen_ = st.total_count;
    ack_readers_count_ = st.current_count;
    std::vector<dds_instance_handle_t> handles(static_cast<std::size_t>(st.current_count) + 16);
    const dds_return_t n = dds_get_matched_subscriptions(acks_.get(), handles.data(), handles.size());
    if (n < 0) return;
    ack_readers_.clear();
    for (dds_return_t i = 0; i < n && static_cast<std::size_t>(i) < handles.size(); ++i) {
      dds_builtintopic_endpoint_t* ep =
          dds_get_matched_subscription_data(acks_.get(), handles[static_cast<std::size_t>(i)]);
      if (!ep) continue;
      ack_readers_.insert(ep->participant_key);
      dds_builtintopic_free_endpoint(ep);
    }
  }

  void report(std::int64_t now) {
    next_report_ns_ = now + kRateLimitReport_ns;
    if (disarms_this_period_ > kDisarmLogLines)
      spdlog::warn("{} disarms in the last {} s ({} of them logged one by one)", disarms_this_period_,
                   kRateLimitReport_ns / 1'000'000'000, kDisarmLogLines);
    disarms_this_period_ = 0;
    if (limited_total_ > 0) {
      std::string who;
      for (const auto& [issuer, n] : limited_) who += (who.empty() ? "" : ", ") + issuer + ": " + std::to_string(n);
      if (limited_others_ > 0) who += ", others: " + std::to_string(limited_others_);
      spdlog::warn(
          "rate limit ({} commands per second and issuer, bursts of {}): {} commands dropped in the last {} s ({})",
          options_.context.rate_per_s, options_.context.burst, limited_total_, kRateLimitReport_ns / 1'000'000'000,
          who);
      limited_.clear();
      limited_total_ = limited_others_ = 0;
    }
    dds_sample_rejected_status_t rejected{};
    if (dds_get_sample_rejected_status(reader_.get(), &rejected) == DDS_RETCODE_OK && rejected.total_count_change > 0)
      spdlog::error("command reader: {} samples rejected (more issuers at once than its resource limits hold)",
                    rejected.total_count_change);
  }

  CommandChannel& channel_;
  SharedState& state_;
  const CommandLoopOptions& options_;
  ipc::QosPtr reader_qos_, disarm_qos_, ack_qos_;
  ipc::Reader<respgate_v1_Command> reader_;
  ipc::Reader<respgate_v1_Disarm> disarms_;
  ipc::Writer<respgate_v1_CommandAck> acks_;
  CommandIdHistory history_;
  IssuerRateLimiter limiter_;
  std::map<std::uint64_t, Pending> pending_;
  std::size_t normal_pending_ = 0, urgent_pending_ = 0;
  std::deque<QueuedAck> acks_waiting_;
  std::unordered_map<dds_instance_handle_t, dds_guid_t> writers_;
  std::set<dds_guid_t, GuidLess> ack_readers_;
  std::uint32_t ack_matches_seen_ = 0, ack_readers_count_ = 0;
  GateStateSnapshot last_state_;
  std::uint64_t next_token_ = 0;
  std::map<std::string, std::uint64_t> limited_;  // this report period, by issuer
  std::uint64_t limited_total_ = 0, limited_others_ = 0;
  std::int64_t next_report_ns_;
  std::size_t disarms_this_period_ = 0;  // a flood of disarms is logged as a summary
};

}  // namespace

void run_commands(std::stop_token stop, ipc::Participant& participant, CommandChannel& channel, SharedState& state,
                  const CommandLoopOptions& options) {
  name_this_thread("rg-command");
  CommandServer server(participant, channel, state, options);
  while (!stop.stop_requested()) {
    state.commands.beat(monotonic_ns());  // supervision.hpp
    try {
      // Short waits: acks waiting for their issuer's reader are looked at between them.
      server.poll(std::chrono::milliseconds(10));
    } catch (const ipc::DdsError& e) {
      spdlog::error("command thread: {}", e.what());
      sleep_for_ns(100'000'000);  // a DDS error, not a command: no busy loop on it
    }
  }
}

}  // namespace respgate
