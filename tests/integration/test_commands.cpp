// Operator commands end to end: respgated on the phantom, NOT armed, a command writer, an ack
// reader and a decision reader in this test, and respgatectl.
//   - not armed: every decision holds with not_armed;
//   - arm: accepted, decisions lose not_armed;
//   - invalid commands (another room: no ack; upside-down window, NaN, out of range, unknown
//     kind, unknown region, duplicate id): refused with the reason, the window unchanged;
//   - armed: parameters refused "the gate is armed: disarm first" (also via respgatectl, exit
//     codes 0 / 1 / 2);
//   - disarm: accepted, HOLD not_armed from the next decision; then a window outside the
//     clinical limits is refused naming the limit, one within them is accepted and the
//     decisions carry it; armed again, the gate that was tracking learns anew (learning).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "command_message.hpp"
#include "core/gating/hold_reasons.hpp"
#include "daemon_process.hpp"
#include "ipc/participant.hpp"
#include "ipc/qos.hpp"
#include "ipc/reader.hpp"
#include "ipc/topics.hpp"
#include "ipc/writer.hpp"

using namespace respgate;

namespace {

using test::now_ns;

constexpr std::int64_t kPeriodNs = 50'000'000;
constexpr double kLower = -30.0, kUpper = 30.0;  // wide: once tracking, the beam stays on

const char* kConfig = R"(
[daemon]
room_id = "cmd"
[sim]
frame_rate_hz = 20.0
rate_bpm = 20.0
abdomen_amplitude_mm = 10.0
seed = 7
[limits]
window_min_mm = -30.0
window_max_mm = 30.0
window_max_width_mm = 60.0
[gate]
region = "abdomen"
window_lower = -30.0
window_upper = 30.0
required_regular_cycles = 2
)";

struct Harness {
  ipc::Participant participant;
  ipc::QosPtr dqos = ipc::qos::decision_reader(std::chrono::nanoseconds(kPeriodNs));
  ipc::Reader<respgate_v1_GatingDecision> decisions{participant, dqos.get()};
  ipc::Writer<respgate_v1_Command> commands{participant, ipc::qos::command_writer().get()};
  ipc::Reader<respgate_v1_CommandAck> acks{participant, ipc::qos::command_ack_reader().get()};
  std::vector<respgate_v1_GatingDecision> got;  // every decision of room "cmd", in order
  std::uint64_t next_id = 1000;

  explicit Harness(int domain) : participant(ipc::Partition::room("cmd"), static_cast<dds_domainid_t>(domain)) {}

  void pump(std::chrono::milliseconds wait) {
    decisions.take_each(wait, [&](const respgate_v1_GatingDecision& d, const dds_sample_info_t&) {
      if (ipc::bounded_view(d.room_id) == "cmd") got.push_back(d);
    });
  }
  // Pumps until pred(newest decision) holds or the timeout; true when it held.
  template <class P>
  bool wait_for(P pred, std::int64_t timeout_ns) {
    const std::int64_t end = now_ns() + timeout_ns;
    std::size_t seen = got.size();
    while (now_ns() < end) {
      pump(std::chrono::milliseconds(20));
      for (; seen < got.size(); ++seen)
        if (pred(got[seen])) return true;
    }
    return false;
  }

  respgate_v1_Command make(const char* kind, double lower = 0.0, double upper = 0.0, const char* region = "",
                           const char* quantity = "", const char* room = "cmd") {
    return test::command_message(room, "test_commands", ++next_id, kind, lower, upper, region, quantity);
  }

  // Sends c, returns its ack (nullopt after the timeout); decisions keep being collected.
  std::optional<respgate_v1_CommandAck> send(const respgate_v1_Command& c, std::int64_t timeout_ns = 3'000'000'000) {
    commands.write(c);
    std::optional<respgate_v1_CommandAck> ack;
    const std::int64_t end = now_ns() + timeout_ns;
    while (!ack && now_ns() < end) {
      acks.take_each(std::chrono::milliseconds(10), [&](const respgate_v1_CommandAck& a, const dds_sample_info_t&) {
        if (ipc::bounded_view(a.issuer) == "test_commands" && a.command_id == c.command_id) ack = a;
      });
      pump(std::chrono::milliseconds(0));
    }
    return ack;
  }
};

bool not_armed(const respgate_v1_GatingDecision& d) { return (d.hold_reasons & kHoldNotArmed) != 0; }

int run_ctl(const std::vector<std::string>& args, int domain, const std::string& log, std::string& output) {
  std::vector<std::string> argv{test::respgatectl_path()};
  argv.insert(argv.end(), args.begin(), args.end());
  test::ChildProcess ctl(argv, {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, log);
  const int rc = ctl.wait_exit(std::chrono::seconds(10));
  output = ctl.log();
  return rc;
}

}  // namespace

TEST_CASE("operator commands over DDS are validated, applied between frames and acknowledged") {
  // Own domain range (200..229): the other integration tests use 100..199.
  const int domain = 200 + static_cast<int>(getpid() % 30);
  const std::string config_path = test::temp_path("commands.toml");
  test::write_file(config_path, kConfig);
  Harness h(domain);
  test::ChildProcess daemon({test::respgated_path(), "--config", config_path},
                            {"RESPGATE_DDS_DOMAIN=" + std::to_string(domain)}, test::temp_path("commands.log"));
  REQUIRE(daemon.started());

  // Not armed: decisions hold with not_armed (collect a second's worth after the first one).
  REQUIRE(h.wait_for([](const auto&) { return true; }, 20'000'000'000));
  h.wait_for([](const auto&) { return false; }, 1'000'000'000);
  REQUIRE(h.got.size() >= 10);
  for (const auto& d : h.got) {
    CHECK(not_armed(d));
    CHECK_FALSE(d.beam_enable);
    CHECK(ipc::bounded_view(d.gating_region) == "abdomen");
    CHECK(ipc::bounded_view(d.gating_quantity) == "displacement_mm");
  }
  // Volatile topics: wait until the daemon's command reader and ack writer are matched.
  const std::int64_t match_end = now_ns() + 10'000'000'000;
  while ((h.commands.matched_subscriptions() == 0 || h.acks.matched_publications() == 0) && now_ns() < match_end)
    h.pump(std::chrono::milliseconds(10));
  REQUIRE(h.commands.matched_subscriptions() > 0);

  const respgate_v1_Command arm = h.make("arm");
  {  // arm
    const auto ack = h.send(arm);
    REQUIRE(ack);
    CHECK(ack->accepted);
    CHECK(ipc::bounded_view(ack->reason).empty());
    CHECK(ack->armed);
    CHECK(ack->window_lower == kLower);
    CHECK(ack->window_upper == kUpper);
    CHECK(ipc::bounded_view(ack->mode) == "amplitude");
    CHECK(ipc::bounded_view(ack->gating_region) == "abdomen");
    CHECK(ipc::bounded_view(ack->gating_quantity) == "displacement_mm");
    CHECK(h.wait_for([](const auto& d) { return !not_armed(d); }, 1'000'000'000));
  }

  {  // invalid commands: refused with the reason, nothing changes
    const std::size_t before = h.got.size();
    // Another room's command: no answer at all.
    CHECK_FALSE(h.send(h.make("disarm", 0, 0, "", "", "other-room"), 1'000'000'000));
    struct Case {
      respgate_v1_Command command;
      const char* reason;
    };
    const double nan = std::numeric_limits<double>::quiet_NaN();
    respgate_v1_Command duplicate = h.make("set_amplitude_window", -2.0, 5.0);
    duplicate.command_id = arm.command_id;
    const Case cases[] = {
        {h.make("set_amplitude_window", 5.0, -2.0), "must be below upper"},
        {h.make("set_amplitude_window", nan, 5.0), "finite"},
        {h.make("set_amplitude_window", -2.0, 5000.0), "within +-1000"},
        {h.make("set_phase_window", 0.2, 1.2), "0..1"},
        {h.make("self_destruct"), "unknown command kind \"self_destruct\""},
        {h.make("set_surrogate", 0, 0, "belly", "displacement_mm"), "unknown region \"belly\""},
        {duplicate, "duplicate command_id"},
    };
    for (const auto& c : cases) {
      const auto ack = h.send(c.command);
      INFO("command " << ipc::bounded_view(c.command.kind) << " [" << c.command.lower << ", " << c.command.upper
                      << "]");
      REQUIRE(ack);
      CHECK_FALSE(ack->accepted);
      INFO("reason: " << ipc::bounded_view(ack->reason));
      CHECK(ipc::bounded_view(ack->reason).find(c.reason) != std::string_view::npos);
      CHECK(ack->armed);
      CHECK(ack->window_lower == kLower);
      CHECK(ack->window_upper == kUpper);
    }
    h.pump(std::chrono::milliseconds(200));
    REQUIRE(h.got.size() > before);
    for (std::size_t i = before; i < h.got.size(); ++i) {
      CHECK_FALSE(not_armed(h.got[i]));  // the other room's disarm did nothing here
      CHECK(h.got[i].window_lower == static_cast<float>(kLower));
      CHECK(h.got[i].window_upper == static_cast<float>(kUpper));
    }
  }

  // Wait for the beam: learning (two regular cycles at 20 bpm) takes several seconds.
  REQUIRE(h.wait_for([](const auto& d) { return d.beam_enable; }, 60'000'000'000));
  {  // parameters do not change under an enabled beam
    const auto ack = h.send(h.make("set_amplitude_window", -5.0, 8.0));
    REQUIRE(ack);
    CHECK_FALSE(ack->accepted);
    CHECK(ipc::bounded_view(ack->reason) == "the gate is armed: disarm first");
    CHECK(ack->window_lower == kLower);
    const auto surrogate = h.send(h.make("set_surrogate", 0, 0, "thorax", "volume_ml"));
    REQUIRE(surrogate);
    CHECK(ipc::bounded_view(surrogate->reason) == "the gate is armed: disarm first");
    CHECK(ipc::bounded_view(surrogate->gating_region) == "abdomen");
  }
  {  // the same through respgatectl, with its exit codes
    std::string out;
    REQUIRE(h.wait_for([](const auto& d) { return d.beam_enable; }, 10'000'000'000));
    int rc = run_ctl({"--room", "cmd", "set-window", "-5", "8"}, domain, test::temp_path("ctl1.log"), out);
    INFO("respgatectl: " << out);
    CHECK(rc == 1);
    CHECK(out.find("refused: the gate is armed: disarm first") != std::string::npos);
    rc = run_ctl({"--room", "cmd", "arm"}, domain, test::temp_path("ctl2.log"), out);
    INFO("respgatectl: " << out);
    CHECK(rc == 0);
    // stdout answers "accepted"; stderr (merged here) first says whether DDS runs secured.
    CHECK(out.find("accepted\n") != std::string::npos);
    CHECK(out.find("refused") == std::string::npos);
    rc = run_ctl({"--room", "nobody-here", "arm", "--timeout", "1"}, domain, test::temp_path("ctl3.log"), out);
    INFO("respgatectl: " << out);
    CHECK(rc == 2);
    CHECK(out.find("no respgated answered for room nobody-here") != std::string::npos);
  }
  {  // disarm: HOLD not_armed from the next decision
    const auto ack = h.send(h.make("disarm"));
    const std::int64_t acked_ns = now_ns();
    REQUIRE(ack);
    CHECK(ack->accepted);
    CHECK_FALSE(ack->armed);
    std::int64_t first_held_ns = 0;
    const std::size_t from = h.got.size();
    h.wait_for([](const auto&) { return false; }, 500'000'000);
    for (std::size_t i = from; i < h.got.size(); ++i) {
      // The ack is published after processing applied the command: every decision made
      // after it holds.
      if (h.got[i].decision_ns <= acked_ns) continue;
      CHECK(not_armed(h.got[i]));
      CHECK_FALSE(h.got[i].beam_enable);
      if (first_held_ns == 0) first_held_ns = h.got[i].decision_ns;
    }
    REQUIRE(first_held_ns != 0);
    CHECK(first_held_ns - acked_ns <= 2 * kPeriodNs);
  }
  {  // disarmed: the window can change within the clinical limits, and the decisions carry it
    const auto outside = h.send(h.make("set_amplitude_window", -1000.0, 1000.0));
    REQUIRE(outside);
    CHECK_FALSE(outside->accepted);
    CHECK(ipc::bounded_view(outside->reason) ==
          "window [-1000, 1000]: below the clinical limit limits.window_min_mm = -30");
    CHECK(outside->window_lower == kLower);
    const auto ack = h.send(h.make("set_amplitude_window", -5.0, 8.0));
    REQUIRE(ack);
    INFO("reason: " << ipc::bounded_view(ack->reason));
    CHECK(ack->accepted);
    CHECK(ack->window_lower == -5.0);
    CHECK(ack->window_upper == 8.0);
    CHECK(h.wait_for([](const auto& d) { return d.window_lower == -5.0f && d.window_upper == 8.0f; }, 1'000'000'000));
    h.pump(std::chrono::milliseconds(200));
    CHECK(h.got.back().window_lower == -5.0f);
    // Armed again: the gate, which was tracking before, learns anew on its new window.
    const auto arm_again = h.send(h.make("arm"));
    REQUIRE(arm_again);
    CHECK(arm_again->accepted);
    CHECK(h.wait_for([](const auto& d) { return !not_armed(d) && (d.hold_reasons & kHoldLearning) && !d.beam_enable; },
                     1'000'000'000));
    const auto disarm_again = h.send(h.make("disarm"));
    REQUIRE(disarm_again);
    CHECK(disarm_again->accepted);
    const auto surrogate = h.send(h.make("set_surrogate", 0, 0, "thorax", "volume_ml"));
    REQUIRE(surrogate);
    CHECK(surrogate->accepted);
    CHECK(h.wait_for(
        [](const auto& d) {
          return ipc::bounded_view(d.gating_region) == "thorax" &&
                 ipc::bounded_view(d.gating_quantity) == "volume_ml" && (d.hold_reasons & kHoldLearning);
        },
        1'000'000'000));
  }

  daemon.signal(SIGTERM);
  CHECK(daemon.wait_exit(std::chrono::seconds(10)) == 0);
  const std::string log = daemon.log();
  INFO("daemon log:\n" << log);
  CHECK(log.find("refused (set_amplitude_window [5, -2])") != std::string::npos);
  // Ours to "other-room" (written in room cmd's partition): counted, never answered.
  // respgatectl's to "nobody-here" lives in partition respgate.nobody-here: never seen here.
  CHECK(log.find("1 for other rooms ignored") != std::string::npos);
}
