#include "ipc/security.hpp"

#include "ipc/dds_error.hpp"
#include "ipc/entity.hpp"

#include <cstring>
#include <fstream>
#include <sstream>

namespace respgate::ipc {

namespace {

std::string property(const dds_qos_t* q, const char* name) {
  char* value = nullptr;
  if (!dds_qget_prop(q, name, &value) || value == nullptr) return {};
  std::string text(value);
  dds_free(value);
  return text;
}

// The properties of the participant's own built-in DCPSParticipant sample.
SecurityState from_builtin(const Participant& participant) {
  dds_guid_t own{};
  check(dds_get_guid(participant.get(), &own), "dds_get_guid");
  const Entity reader(check(dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
                            "dds_create_reader(DCPSParticipant)"));
  constexpr int32_t kBatch = 64;
  SecurityState state;
  // Local entities are in the built-in reader as soon as it exists; remote ones may be too, so
  // take batches (this reader is ours alone) until our own participant turns up.
  for (bool found = false; !found;) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = check(dds_take(reader.get(), samples, infos, kBatch, kBatch), "dds_take(DCPSParticipant)");
    if (n == 0) break;
    for (dds_return_t i = 0; i < n && !found; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* p = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
      if (std::memcmp(&p->key, &own, sizeof own) != 0 || p->qos == nullptr) continue;
      found = true;
      state.secured = !property(p->qos, "dds.sec.auth.library.path").empty();
      state.identity_certificate = property(p->qos, "dds.sec.auth.identity_certificate");
      state.permissions = property(p->qos, "dds.sec.access.permissions");
    }
    static_cast<void>(dds_return_loan(reader.get(), samples, n));
  }
  return state;
}

std::string read_uri(const std::string& uri) {
  constexpr std::string_view kFile = "file:";
  if (uri.compare(0, kFile.size(), kFile) != 0) return {};
  std::ifstream in(uri.substr(kFile.size()));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

std::string subject_from_permissions(const std::string& document) {
  constexpr std::string_view kOpen = "<subject_name>";
  constexpr std::string_view kClose = "</subject_name>";
  const std::size_t begin = document.find(kOpen);
  if (begin == std::string::npos) return {};
  const std::size_t from = begin + kOpen.size();
  const std::size_t end = document.find(kClose, from);
  if (end == std::string::npos) return {};
  return document.substr(from, end - from);
}

SecurityState security_state(const Participant& participant) {
  SecurityState state = from_builtin(participant);
  if (state.secured) state.subject = subject_from_permissions(read_uri(state.permissions));
  return state;
}

std::string describe(const SecurityState& state, const Partition& partition) {
  std::string text;
  if (state.secured) {
    text = "secured (DDS Security) as ";
    text += state.subject.empty() ? state.identity_certificate : state.subject;
  } else {
    text = "UNSECURED (no DDS Security in the Cyclone configuration)";
  }
  return text + ", partition " + partition.name();
}

}  // namespace respgate::ipc

namespace respgate::ipc {

SecurityVerdict judge_security(const SecurityState& state, bool require_security, bool development_setup) noexcept {
  if (state.secured) return SecurityVerdict::kSecured;
  if (!require_security) return SecurityVerdict::kUnsecuredNotRequired;
  return development_setup ? SecurityVerdict::kUnsecuredDevelopment : SecurityVerdict::kRefused;
}

std::string security_message(SecurityVerdict verdict, const SecurityState& state, const Partition& partition,
                             const std::string& override_hint) {
  const std::string what = "DDS: " + describe(state, partition);
  switch (verdict) {
    case SecurityVerdict::kSecured: return what;
    case SecurityVerdict::kUnsecuredNotRequired:
      return what + "; any participant on this domain can read and write: loopback, demos and tests only";
    case SecurityVerdict::kUnsecuredDevelopment:
      return what + "; DDS Security is required (--require-security) but " + override_hint +
             " says this is a DEVELOPMENT SETUP: never use it beside a patient";
    case SecurityVerdict::kRefused: break;
  }
  return what + "; refusing to start: --require-security needs DDS Security (CYCLONEDDS_URI=" +
         "file://NET.xml,file://PKI/IDENTITY/security.xml, see README \"Deploying on a network\"); " +
         "on a development bench only: " + override_hint + " (exit " + std::to_string(kExitUnsecured) + ")";
}

}  // namespace respgate::ipc
