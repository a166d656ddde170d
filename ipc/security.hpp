#pragma once
// Whether a participant runs with DDS Security, and as whom.
//
// How it is known (Cyclone 0.10.2, checked on this build): the security plugins come from the
// Cyclone configuration (<Domain><Security>, CYCLONEDDS_URI) or from participant QoS
// properties. dds_get_qos on the participant does NOT show the ones from the configuration,
// but the participant's own DCPSParticipant built-in topic sample carries the properties the
// participant was really created with (dds.sec.auth.library.path, ...). A participant with
// them exists only if authentication and access control accepted its certificate and signed
// permissions, so that sample is the evidence used here. Not finding it counts as unsecured
// (the side on which --require-security refuses).
//
// The subject: the <subject_name> of the signed permissions document the participant uses
// (a file: URI). Access control refuses a participant whose permissions name another subject
// than its certificate, so it is the certificate's subject (RFC 2253 form, as site-pki.sh
// writes it). Empty when it cannot be read (then the identity certificate's URI still says
// which identity).
#include "ipc/participant.hpp"

#include <string>

namespace respgate::ipc {

struct SecurityState {
  bool secured = false;
  std::string subject;               // e.g. "CN=daemon-room1,O=respgate"; "" if unknown
  std::string identity_certificate;  // the dds.sec.auth.identity_certificate URI
  std::string permissions;           // the dds.sec.access.permissions URI
};

// Throws DdsError when the built-in topic cannot be read.
SecurityState security_state(const Participant& participant);

// One line for a start-up log: "secured (DDS Security) as CN=...,O=..., partition respgate.room1"
// or "UNSECURED (no DDS Security in the Cyclone configuration), partition respgate.room1".
std::string describe(const SecurityState& state, const Partition& partition);

// Start-up policy of respgated and respgate-linac (their --require-security, used by the
// systemd units): an unsecured participant is refused unless the configuration says
// explicitly that this is a development setup.
enum class SecurityVerdict {
  kSecured,               // runs with DDS Security
  kUnsecuredNotRequired,  // unsecured, and nothing required it (loopback demo, tests)
  kUnsecuredDevelopment,  // unsecured, required, but the development override is set: warn
  kRefused,               // unsecured and required: the tool exits kExitUnsecured
};
SecurityVerdict judge_security(const SecurityState& state, bool require_security, bool development_setup) noexcept;

// Exit status of a tool that refuses to run unsecured (sysexits.h EX_NOPERM). The units list it
// in RestartPreventExitStatus=: a restart cannot fix a missing PKI.
inline constexpr int kExitUnsecured = 77;

// The message to log for a verdict (one line; names what to do about it). override_hint names
// the tool's development override, e.g. "security.development_setup = true".
std::string security_message(SecurityVerdict verdict, const SecurityState& state, const Partition& partition,
                             const std::string& override_hint);

// Extracts the first <subject_name> of a permissions document (its clear text; S/MIME
// signed with -text keeps the XML readable). "" when there is none.
std::string subject_from_permissions(const std::string& document);

}  // namespace respgate::ipc
