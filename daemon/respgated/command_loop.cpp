// [commands/issue 4] The command thread.
#include "daemon/respgated/command_loop.hpp"

#include <chrono>
#include <cstring>
#include <map>
#include <set>

#include <spdlog/spdlog.h>

#include "daemon/respgated/clock.hpp"
#include "daemon/respgated/realtime.hpp"
#include "ipc/dds_error.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"

namespace respgate {

namespace {

// An issuer whose participant has no matched CommandAck reader yet (discovery still under
// way) gets its ack after at most this long; it is sent then in any case.
constexpr std::int64_t kAckReaderWait_ns = 500'000'000;

struct Pending {
  std::string issuer;
  std::uint64_t command_id = 0;
  std::string description;
  dds_instance_handle_t publication = 0;  // the issuer's writer
};

bool same_guid(const dds_guid_t& a, const dds_guid_t& b) { return std::memcmp(a.v, b.v, sizeof a.v) == 0; }

class CommandServer {
 public:
  CommandServer(ipc::Participant& participant, CommandChannel& channel, SharedState& state, const CommandLoopOptions& options)
      : channel_(channel),
        state_(state),
        options_(options),
        reader_qos_(ipc::qos::command_reader()),
        ack_qos_(ipc::qos::command_ack_writer()),
        reader_(participant, reader_qos_.get()),
        acks_(participant, ack_qos_.get()),
        last_state_(options.initial_state) {}

  void poll(std::chrono::nanoseconds wait) {
    reader_.take_each(wait, [&](const respgate_v1_Command& c, const dds_sample_info_t& info) { receive(c, info); });
    CommandOutcome o;
    while (channel_.outcomes.try_pop(o)) answer(o);
  }

 private:
  void receive(const respgate_v1_Command& c, const dds_sample_info_t& info) {
    if (ipc::bounded_view(c.room_id) != options_.context.room_id) {
      state_.commands_other_room.fetch_add(1, std::memory_order_relaxed);
      return;  // another room's daemon answers it
    }
    state_.commands_received.fetch_add(1, std::memory_order_relaxed);
    Pending p{std::string(ipc::bounded_view(c.issuer)), c.command_id, describe_command(c), info.publication_handle};
    spdlog::info("command {} from {}: {}", p.command_id, p.issuer, p.description);
    Validation v = validate_command(c, options_.context, history_);
    if (!v.valid) {
      refuse(p, v.reason);
      return;
    }
    if (pending_.size() >= kCommandQueueDepth) {  // keeps the outcome ring from ever filling
      refuse(p, "busy: too many commands waiting to be applied");
      return;
    }
    v.command.token = ++next_token_;
    v.command.queued_ns = monotonic_ns();
    if (!channel_.commands.try_push(v.command)) {
      refuse(p, "busy: command queue full");
      return;
    }
    pending_.emplace(v.command.token, std::move(p));
  }

  void answer(const CommandOutcome& o) {
    const auto it = pending_.find(o.token);
    if (it == pending_.end()) return;  // cannot happen: every token is pending until answered
    const Pending p = std::move(it->second);
    pending_.erase(it);
    last_state_ = o.state;
    if (o.refusal == ApplyRefusal::kNone) {
      state_.commands_accepted.fetch_add(1, std::memory_order_relaxed);
      spdlog::info("command {} from {}: accepted ({}): armed {}, {} gating, window [{}, {}], phase [{}, {}], surrogate {}.{}",
                   p.command_id, p.issuer, p.description, o.state.armed ? "yes" : "no", gate_mode_name(o.state.mode),
                   o.state.window_lower, o.state.window_upper, o.state.phase_lower, o.state.phase_upper,
                   region_name(o.state.region_index), gating_quantity_name(o.state.quantity));
      publish(p, true, "");
    } else {
      refuse(p, apply_refusal_text(o.refusal));
    }
  }

  void refuse(const Pending& p, const std::string& reason) {
    state_.commands_refused.fetch_add(1, std::memory_order_relaxed);
    spdlog::warn("command {} from {}: refused ({}): {}", p.command_id, p.issuer, p.description, reason);
    publish(p, false, reason);
  }

  std::string region_name(int index) const {
    const auto& names = options_.context.region_names;
    return index >= 0 && static_cast<std::size_t>(index) < names.size() ? names[static_cast<std::size_t>(index)]
                                                                       : "region" + std::to_string(index);
  }

  void publish(const Pending& p, bool accepted, const std::string& reason) {
    wait_for_ack_reader(p.publication);
    respgate_v1_CommandAck a{};
    ipc::copy_bounded(a.room_id, options_.context.room_id);
    ipc::copy_bounded(a.issuer, p.issuer);
    a.command_id = p.command_id;
    a.ack_utc_ns = utc_ns();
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
    try {
      acks_.write(a);
    } catch (const ipc::DdsError& e) {
      spdlog::error("publishing the ack of command {} from {}: {}", p.command_id, p.issuer, e.what());
    }
  }

  // Acks are volatile: one written before the issuer's ack reader has matched ours is lost.
  // The issuer saw our command reader before it wrote, but discovery runs both ways
  // independently, so wait (bounded) until our ack writer sees a reader of the command's
  // participant. Participants already seen are remembered.
  void wait_for_ack_reader(dds_instance_handle_t publication) {
    dds_builtintopic_endpoint_t* writer = dds_get_matched_publication_data(reader_.get(), publication);
    if (!writer) return;  // the issuer is gone already
    const dds_guid_t participant = writer->participant_key;
    dds_builtintopic_free_endpoint(writer);
    for (const auto& known : ready_participants_)
      if (same_guid(known, participant)) return;
    const std::int64_t end = monotonic_ns() + kAckReaderWait_ns;
    do {
      dds_instance_handle_t handles[64];
      const dds_return_t n = dds_get_matched_subscriptions(acks_.get(), handles, 64);
      for (dds_return_t i = 0; i < std::min<dds_return_t>(n, 64); ++i) {
        dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(acks_.get(), handles[i]);
        if (!ep) continue;
        const bool match = same_guid(ep->participant_key, participant);
        dds_builtintopic_free_endpoint(ep);
        if (match) {
          if (ready_participants_.size() >= 256) ready_participants_.erase(ready_participants_.begin());
          ready_participants_.push_back(participant);
          return;
        }
      }
      sleep_for_ns(5'000'000);
    } while (monotonic_ns() < end);
  }

  CommandChannel& channel_;
  SharedState& state_;
  const CommandLoopOptions& options_;
  ipc::QosPtr reader_qos_, ack_qos_;
  ipc::Reader<respgate_v1_Command> reader_;
  ipc::Writer<respgate_v1_CommandAck> acks_;
  CommandIdHistory history_;
  std::map<std::uint64_t, Pending> pending_;
  std::vector<dds_guid_t> ready_participants_;
  GateStateSnapshot last_state_;
  std::uint64_t next_token_ = 0;
};

}  // namespace

void run_commands(ipc::Participant& participant, CommandChannel& channel, SharedState& state,
                  const CommandLoopOptions& options) {
  name_this_thread("rg-command");
  CommandServer server(participant, channel, state, options);
  while (state.running.load(std::memory_order_relaxed)) {
    state.commands.beat(monotonic_ns());  // supervision.hpp
    try {
      server.poll(std::chrono::milliseconds(10));
    } catch (const ipc::DdsError& e) {
      spdlog::error("command thread: {}", e.what());
      sleep_for_ns(100'000'000);
    }
  }
}

}  // namespace respgate
