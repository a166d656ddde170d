// The command validation and application (pure: no DDS, no threads), the clinical window
// limits, the per-issuer rate limit, and the gate's setters.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>

#include "command_message.hpp"
#include "core/gating/gate.hpp"
#include "core/gating/hold_reasons.hpp"
#include "core/gating/window_limits.hpp"
#include "core/pipeline/pipeline.hpp"
#include "daemon/respgated/command_record.hpp"
#include "daemon/respgated/commands.hpp"
#include "ipc/topics.hpp"

using namespace respgate;

namespace {

CommandContext context() {
  CommandContext c;
  c.room_id = "r1";
  c.region_names = {"thorax", "abdomen"};
  c.window_unit = WindowUnit::kSignal;
  c.hysteresis = 0.2;
  return c;
}

respgate_v1_Command command(const char* kind, std::uint64_t id, double lower = 0.0, double upper = 0.0,
                            const char* region = "", const char* quantity = "") {
  return test::command_message("r1", "tester", id, kind, lower, upper, region, quantity);
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

TEST_CASE("valid commands pass with their arguments") {
  const CommandContext ctx = context();
  CommandIdHistory h;
  auto v = validate_command(command("arm", 1), ctx, h);
  CHECK(v.valid);
  CHECK(v.command.kind == CommandKind::kArm);
  CHECK(validate_command(command("disarm", 2), ctx, h).command.kind == CommandKind::kDisarm);
  CHECK(validate_command(command("reset_baseline", 3), ctx, h).valid);
  v = validate_command(command("set_amplitude_window", 4, -1.5, 3.0), ctx, h);
  REQUIRE(v.valid);
  CHECK(v.command.kind == CommandKind::kSetAmplitudeWindow);
  CHECK(v.command.lower == -1.5);
  CHECK(v.command.upper == 3.0);
  CHECK(validate_command(command("set_phase_window", 5, 0.3, 0.7), ctx, h).valid);
  CHECK(validate_command(command("set_phase_window", 6, 0.9, 0.1), ctx, h).valid);  // across end of inhale
  CHECK(validate_command(command("set_phase_window", 7, 0.0, 1.0), ctx, h).valid);
  v = validate_command(command("set_surrogate", 8, 0, 0, "thorax", "volume_ml"), ctx, h);
  REQUIRE(v.valid);
  CHECK(v.command.region_index == 0);
  CHECK(v.command.quantity == GatingQuantity::kVolume);
  v = validate_command(command("set_surrogate", 9, 0, 0, "abdomen", "displacement_mm"), ctx, h);
  REQUIRE(v.valid);
  CHECK(v.command.region_index == 1);
  CHECK(v.command.quantity == GatingQuantity::kDisplacement);
}

TEST_CASE("invalid commands are refused with a readable reason") {
  const CommandContext ctx = context();
  CommandIdHistory h;
  std::uint64_t id = 100;
  const auto refused = [&](const respgate_v1_Command& c, const std::string& part) {
    const Validation v = validate_command(c, ctx, h);
    INFO("reason: " << v.reason);
    CHECK_FALSE(v.valid);
    CHECK(v.reason.find(part) != std::string::npos);
    CHECK(v.reason.size() < 127);  // fits CommandAck.reason
  };
  refused(command("explode", ++id), "unknown command kind \"explode\"");
  refused(command("", ++id), "unknown command kind");
  refused(command("ARM", ++id), "unknown command kind");
  refused(command("set_amplitude_window", ++id, 3.0, -1.0), "must be below upper");
  refused(command("set_amplitude_window", ++id, 2.0, 2.0), "must be below upper");
  refused(command("set_amplitude_window", ++id, kNaN, 3.0), "finite");
  refused(command("set_amplitude_window", ++id, -1.0, kInf), "finite");
  refused(command("set_amplitude_window", ++id, -1.0, 1e6), "within +-1000");
  refused(command("set_amplitude_window", ++id, -2000.0, 1.0), "within +-1000");
  refused(command("set_amplitude_window", ++id, 1.0, 1.3), "twice the hysteresis");
  refused(command("set_phase_window", ++id, -0.1, 0.5), "0..1");
  refused(command("set_phase_window", ++id, 0.2, 1.5), "0..1");
  refused(command("set_phase_window", ++id, 0.4, 0.4), "empty");
  refused(command("set_phase_window", ++id, kNaN, 0.4), "finite");
  refused(command("set_surrogate", ++id, 0, 0, "belly", "displacement_mm"),
          "unknown region \"belly\" (regions: thorax, abdomen)");
  refused(command("set_surrogate", ++id, 0, 0, "thorax", "pressure"), "unknown quantity \"pressure\"");
  refused(command("set_surrogate", ++id, 0, 0, "thorax", ""), "unknown quantity");
  auto anonymous = command("arm", ++id);
  anonymous.issuer[0] = '\0';
  refused(anonymous, "issuer is empty");
  auto not_text = command("arm", ++id);
  ipc::copy_bounded(not_text.issuer, "op\xC3(\xFF");
  refused(not_text, "issuer is not valid UTF-8");
  auto overlong = command("arm", ++id);
  ipc::copy_bounded(overlong.issuer, "\xC0\xAF");  // '/' as an overlong form
  refused(overlong, "issuer is not valid UTF-8");
  auto accented = command("arm", ++id);
  ipc::copy_bounded(accented.issuer, "th\xC3\xA9rapeute \xE2\x9C\x93");  // é and a check mark: fine
  CHECK(validate_command(accented, ctx, h).valid);
  auto control = command("a\x01rm", ++id);
  const Validation v = validate_command(control, ctx, h);
  CHECK(v.reason.find('\x01') == std::string::npos);  // never echoed
}

TEST_CASE("a command record with bytes that are no UTF-8 is still written, as valid JSON") {
  GateCommand g;
  g.kind = CommandKind::kArm;
  ipc::copy_bounded(g.issuer, "op\xFF");
  const CommandRecord r = processing_record(g, CommandOutcome{}, 1);
  std::string json;
  REQUIRE_NOTHROW(json = command_record_json(r, {"thorax"}, WindowLimits{}));
  CHECK(json.find("\xEF\xBF\xBD") != std::string::npos);  // U+FFFD in place of the byte
}

TEST_CASE("a command id is used once per issuer, whatever the first outcome") {
  const CommandContext ctx = context();
  CommandIdHistory h;
  CHECK(validate_command(command("arm", 7), ctx, h).valid);
  const Validation dup = validate_command(command("disarm", 7), ctx, h);
  CHECK_FALSE(dup.valid);
  CHECK(dup.reason.find("duplicate command_id 7") != std::string::npos);
  // A refused command's id is used as well.
  CHECK_FALSE(validate_command(command("explode", 8), ctx, h).valid);
  CHECK(validate_command(command("arm", 8), ctx, h).reason.find("duplicate") != std::string::npos);
  // Another issuer may use the same id.
  auto other = command("arm", 7);
  ipc::copy_bounded(other.issuer, "someone else");
  CHECK(validate_command(other, ctx, h).valid);
}

TEST_CASE("the command id history is bounded") {
  CommandIdHistory h;
  for (std::uint64_t i = 0; i < CommandIdHistory::kMaxIds + 10; ++i) REQUIRE(h.insert("a", i));
  CHECK_FALSE(h.insert("a", CommandIdHistory::kMaxIds + 5));  // recent ones are remembered
  CHECK(h.insert("a", 0));                                    // the oldest were forgotten
  for (std::size_t i = 0; i < CommandIdHistory::kMaxIssuers + 5; ++i)
    REQUIRE(h.insert("issuer" + std::to_string(i), 1));
  CHECK_FALSE(h.insert("issuer" + std::to_string(CommandIdHistory::kMaxIssuers + 4), 1));
}

TEST_CASE("the gate's setters refuse invalid values and change nothing then") {
  GateConfig config;
  config.window_lower = -1.0;
  config.window_upper = 2.5;
  Gate gate(config);
  CHECK_FALSE(gate.set_amplitude_window(3.0, 1.0));
  CHECK_FALSE(gate.set_amplitude_window(kNaN, 1.0));
  CHECK(gate.config().window_lower == -1.0);
  CHECK(gate.config().window_upper == 2.5);
  CHECK(gate.set_amplitude_window(-2.0, 4.0));
  CHECK(gate.config().window_lower == -2.0);
  CHECK(gate.config().window_upper == 4.0);
  CHECK(gate.config().mode == GateMode::kAmplitude);

  CHECK_FALSE(gate.set_phase_window(0.5, 0.5));
  CHECK_FALSE(gate.set_phase_window(-0.5, 0.5));
  CHECK(gate.config().mode == GateMode::kAmplitude);
  CHECK(gate.set_phase_window(0.8, 0.2));
  CHECK(gate.config().mode == GateMode::kPhase);
  CHECK(gate.config().phase_lower == 0.8);

  CHECK_FALSE(gate.set_surrogate(-1, GatingQuantity::kVolume));
  CHECK(gate.config().quantity == GatingQuantity::kDisplacement);
  CHECK(gate.set_surrogate(0, GatingQuantity::kVolume));
  CHECK(gate.config().region_index == 0);
  CHECK(gate.config().quantity == GatingQuantity::kVolume);
  CHECK(gate.state() == Gate::State::kLearning);
  // The new parameters survive the reset that set_surrogate does.
  CHECK(gate.config().mode == GateMode::kPhase);
}

TEST_CASE("clinical window limits: each limit is found and named") {
  const WindowLimits l;  // the defaults
  const auto mm = [&](double lo, double hi) {
    return check_amplitude_window_limits(lo, hi, GatingQuantity::kDisplacement, WindowUnit::kSignal, l);
  };
  CHECK(mm(-1.0, 2.5) == WindowLimit::kNone);
  CHECK(mm(-5.0, 1.0) == WindowLimit::kNone);  // edges inclusive
  CHECK(mm(-1000.0, 1000.0) == WindowLimit::kMinMm);
  CHECK(mm(-1.0, 12.0) == WindowLimit::kMaxMm);
  CHECK(mm(-4.0, 4.0) == WindowLimit::kMaxWidthMm);
  CHECK(check_amplitude_window_limits(-100.0, 250.0, GatingQuantity::kVolume, WindowUnit::kSignal, l) ==
        WindowLimit::kNone);
  CHECK(check_amplitude_window_limits(-100.0, 400.0, GatingQuantity::kVolume, WindowUnit::kSignal, l) ==
        WindowLimit::kMaxWidthMl);
  CHECK(check_amplitude_window_limits(0.0, 30.0, GatingQuantity::kVolume, WindowUnit::kPercentOfAmplitude, l) ==
        WindowLimit::kNone);
  CHECK(check_amplitude_window_limits(-30.0, 10.0, GatingQuantity::kDisplacement, WindowUnit::kPercentOfAmplitude, l) ==
        WindowLimit::kMinPercent);
  CHECK(check_phase_window_limits(0.35, 0.65, l) == WindowLimit::kNone);
  CHECK(check_phase_window_limits(0.1, 0.9, l) == WindowLimit::kPhaseMaxWidth);
  CHECK(check_phase_window_limits(0.9, 0.2, l) == WindowLimit::kNone);           // across end of inhale: 0.3 wide
  CHECK(check_phase_window_limits(0.6, 0.2, l) == WindowLimit::kPhaseMaxWidth);  // 0.6 wide
  CHECK(describe_window_limit(WindowLimit::kMaxWidthMm, l) ==
        "wider than the clinical limit limits.window_max_width_mm = 6");
  CHECK(describe_window_limit(WindowLimit::kMinMm, l) == "below the clinical limit limits.window_min_mm = -5");
}

namespace {
// A pipeline on a small camera: the commands' rules need no frames.
struct GateUnderTest {
  std::atomic<bool> armed{false};
  Pipeline pipeline{CameraIntrinsics::with_fov(64, 48, 60.0), PipelineConfig{}};
  WindowLimits limits;
  std::uint64_t token = 0;
  CommandOutcome apply(CommandKind kind, double lower = 0.0, double upper = 0.0, int region = 0,
                       GatingQuantity q = GatingQuantity::kDisplacement) {
    GateCommand c;
    c.token = ++token;
    c.kind = kind;
    c.lower = lower;
    c.upper = upper;
    c.region_index = region;
    c.quantity = q;
    return apply_gate_command(pipeline, armed, c, limits, 0);
  }
};
}  // namespace

TEST_CASE("parameters change only while disarmed, within the clinical limits, and the gate learns anew when armed") {
  GateUnderTest g;
  REQUIRE(g.apply(CommandKind::kArm).refusal == ApplyRefusal::kNone);
  CHECK(g.armed);
  // Armed: every parameter command is refused, whatever the beam does, and nothing changes.
  for (const CommandKind kind : {CommandKind::kSetAmplitudeWindow, CommandKind::kSetPhaseWindow,
                                 CommandKind::kSetSurrogate, CommandKind::kResetBaseline}) {
    const CommandOutcome o = g.apply(kind, 0.3, 0.6);
    CHECK(o.refusal == ApplyRefusal::kArmed);
    GateCommand c;
    c.kind = kind;
    CHECK(command_refusal_reason(c, o, g.limits) == "the gate is armed: disarm first");
  }
  CHECK(g.pipeline.gate_config().window_lower == -1.0);
  CHECK(g.pipeline.gate_config().mode == GateMode::kAmplitude);
  CHECK_FALSE(g.pipeline.relearn_on_arm());

  REQUIRE(g.apply(CommandKind::kDisarm).refusal == ApplyRefusal::kNone);
  // Disarmed, outside the limits: refused, naming the limit.
  {
    GateCommand c;
    c.kind = CommandKind::kSetAmplitudeWindow;
    c.lower = -1000.0;
    c.upper = 1000.0;
    const CommandOutcome o = apply_gate_command(g.pipeline, g.armed, c, g.limits, 0);
    CHECK(o.refusal == ApplyRefusal::kOutsideLimits);
    const std::string reason = command_refusal_reason(c, o, g.limits);
    CHECK(reason == "window [-1000, 1000]: below the clinical limit limits.window_min_mm = -5");
    CHECK(reason.size() < 128);
    CHECK(g.pipeline.gate_config().window_lower == -1.0);
  }
  CHECK(g.apply(CommandKind::kSetAmplitudeWindow, -3.0, 4.0).refusal == ApplyRefusal::kOutsideLimits);  // 7 mm wide
  CHECK(g.apply(CommandKind::kSetPhaseWindow, 0.1, 0.9).refusal == ApplyRefusal::kOutsideLimits);
  CHECK_FALSE(g.pipeline.relearn_on_arm());
  // Within them: applied.
  CHECK(g.apply(CommandKind::kSetAmplitudeWindow, -2.0, 3.0).refusal == ApplyRefusal::kNone);
  CHECK(g.pipeline.gate_config().window_lower == -2.0);
  CHECK(g.pipeline.gate_config().window_upper == 3.0);
  CHECK(g.pipeline.relearn_on_arm());
  // A surrogate whose unit the window does not suit: refused until the window does.
  g.limits.max_width_ml = 2.0;
  {
    GateCommand c;
    c.kind = CommandKind::kSetSurrogate;
    c.region_index = 0;
    c.quantity = GatingQuantity::kVolume;
    const CommandOutcome o = apply_gate_command(g.pipeline, g.armed, c, g.limits, 0);
    CHECK(o.refusal == ApplyRefusal::kOutsideLimits);
    CHECK(command_refusal_reason(c, o, g.limits).find("limits.window_max_width_ml = 2") != std::string::npos);
    CHECK(g.pipeline.gate_config().quantity == GatingQuantity::kDisplacement);
  }
  g.limits = WindowLimits{};
  CHECK(g.apply(CommandKind::kSetSurrogate, 0, 0, 0, GatingQuantity::kVolume).refusal == ApplyRefusal::kNone);
  CHECK(g.pipeline.gate_config().quantity == GatingQuantity::kVolume);

  // Arming again: the first armed decision starts the learning anew.
  FrameResult r;
  g.pipeline.process_missing_frame(1'000'000, false, 0, r);
  CHECK(g.pipeline.relearn_on_arm());  // not while disarmed
  REQUIRE(g.apply(CommandKind::kArm).refusal == ApplyRefusal::kNone);
  g.pipeline.process_missing_frame(2'000'000, true, 0, r);
  CHECK_FALSE(g.pipeline.relearn_on_arm());
  CHECK((r.hold_reasons & kHoldLearning) != 0);
}

TEST_CASE("a disarm is applied however long it waited; anything else expires") {
  GateUnderTest g;
  g.armed = true;
  GateCommand c;
  c.kind = CommandKind::kDisarm;
  c.queued_ns = 0;
  CHECK(apply_gate_command(g.pipeline, g.armed, c, g.limits, 10 * kCommandExpiry_ns).refusal == ApplyRefusal::kNone);
  CHECK_FALSE(g.armed);
  c.kind = CommandKind::kArm;
  CHECK(apply_gate_command(g.pipeline, g.armed, c, g.limits, 10 * kCommandExpiry_ns).refusal == ApplyRefusal::kExpired);
  CHECK_FALSE(g.armed);
}

TEST_CASE("the per-issuer rate limit: a burst, then the rate; other issuers unaffected; bounded") {
  IssuerRateLimiter limiter(10.0, 5.0);
  std::int64_t t = 1'000'000'000;
  int allowed = 0;
  for (int i = 0; i < 100; ++i) allowed += limiter.allow("flood", t) ? 1 : 0;
  CHECK(allowed == 5);
  CHECK(limiter.allow("operator", t));  // its own bucket
  t += 500'000'000;                     // half a second: 5 more
  allowed = 0;
  for (int i = 0; i < 100; ++i) allowed += limiter.allow("flood", t) ? 1 : 0;
  CHECK(allowed == 5);
  for (std::size_t i = 0; i < IssuerRateLimiter::kMaxIssuers + 100; ++i) limiter.allow("issuer" + std::to_string(i), t);
  CHECK(limiter.issuers() == IssuerRateLimiter::kMaxIssuers);
}

TEST_CASE("breath-hold commands: validated, refused while armed and outside the clinical limits") {
  CommandContext ctx;
  ctx.region_names = {"thorax", "abdomen"};
  CommandIdHistory h;
  CHECK(validate_command(command("set_breath_hold_window", 1, 8.0, 12.0), ctx, h).valid);
  CHECK(validate_command(command("set_breath_hold_reference", 2), ctx, h).valid);
  CHECK(validate_command(command("set_breath_hold_window", 3, 12.0, 8.0), ctx, h).reason.find("below upper") !=
        std::string::npos);
  CHECK(validate_command(command("set_breath_hold_window", 4, kNaN, 8.0), ctx, h).reason.find("finite") !=
        std::string::npos);

  GateUnderTest g;
  REQUIRE(g.apply(CommandKind::kArm).refusal == ApplyRefusal::kNone);
  for (const CommandKind kind : {CommandKind::kSetBreathHoldWindow, CommandKind::kSetBreathHoldReference}) {
    const CommandOutcome o = g.apply(kind, 9.0, 13.0);
    CHECK(o.refusal == ApplyRefusal::kArmed);
    CHECK_FALSE(o.state.breath_hold_reference_pending);
  }
  CHECK(g.pipeline.gate_config().mode == GateMode::kAmplitude);
  CHECK(g.pipeline.gate_config().breath_hold.lower == 8.0);
  CHECK_FALSE(g.pipeline.breath_hold_reference_pending());

  REQUIRE(g.apply(CommandKind::kDisarm).refusal == ApplyRefusal::kNone);
  // Outside the limits (defaults +3 .. +30 mm, at most 8 mm wide): refused, naming the limit.
  {
    GateCommand c;
    c.kind = CommandKind::kSetBreathHoldWindow;
    c.lower = 1.0;
    c.upper = 6.0;
    const CommandOutcome o = apply_gate_command(g.pipeline, g.armed, c, g.limits, 0);
    CHECK(o.refusal == ApplyRefusal::kOutsideLimits);
    CHECK(command_refusal_reason(c, o, g.limits) ==
          "breath-hold band [1, 6]: below the clinical limit limits.breath_hold_min_mm = 3");
  }
  CHECK(g.apply(CommandKind::kSetBreathHoldWindow, 25.0, 35.0).limit == WindowLimit::kBreathHoldMaxMm);
  CHECK(g.apply(CommandKind::kSetBreathHoldWindow, 5.0, 14.0).limit == WindowLimit::kBreathHoldMaxWidthMm);
  CHECK(g.pipeline.gate_config().mode == GateMode::kAmplitude);
  CHECK_FALSE(g.pipeline.relearn_on_arm());
  // Within them: applied, and the gate switches to breath-hold gating.
  const CommandOutcome set = g.apply(CommandKind::kSetBreathHoldWindow, 9.0, 13.0);
  CHECK(set.refusal == ApplyRefusal::kNone);
  CHECK(set.state.mode == GateMode::kBreathHold);
  CHECK(set.state.breath_hold_lower == 9.0);
  CHECK(set.state.breath_hold_upper == 13.0);
  CHECK(g.pipeline.relearn_on_arm());
  // The reference: its bounds are the limits for the live surrogate.
  GateCommand reference;
  reference.kind = CommandKind::kSetBreathHoldReference;
  const GateCommand prepared = prepare_gate_command(reference, g.pipeline, g.limits);
  CHECK(prepared.lower == 3.0);
  CHECK(prepared.upper == 30.0);
  const CommandOutcome o = apply_gate_command(g.pipeline, g.armed, reference, g.limits, 0);
  CHECK(o.refusal == ApplyRefusal::kNone);
  CHECK(o.state.breath_hold_reference_pending);
  // Armed before the reference hold: the request outlives the relearning on arm.
  REQUIRE(g.apply(CommandKind::kArm).refusal == ApplyRefusal::kNone);
  FrameResult r;
  g.pipeline.process_missing_frame(1'000'000, true, 0, r);
  CHECK_FALSE(g.pipeline.relearn_on_arm());
  CHECK(g.pipeline.breath_hold_reference_pending());
  CHECK((r.hold_reasons & (kHoldTakingReference | kHoldNoBaseline)) == (kHoldTakingReference | kHoldNoBaseline));
  CHECK(r.gate_mode == GateMode::kBreathHold);
}
