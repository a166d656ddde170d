#include "ipc/participant.hpp"

#include "ipc/dds_error.hpp"
#include "ipc/qos.hpp"

#include <charconv>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace respgate::ipc {

namespace {
// Cyclone's default port mapping (7400 + 250 * domain) overflows 16 bits above 230.
constexpr dds_domainid_t kMaxDomainId = 230;
}  // namespace

dds_domainid_t domain_from_env() {
  const char* text = std::getenv("RESPGATE_DDS_DOMAIN");
  if (text == nullptr || *text == '\0') return DDS_DOMAIN_DEFAULT;
  const std::string_view view(text);
  dds_domainid_t domain = 0;
  const auto [end, ec] = std::from_chars(view.data(), view.data() + view.size(), domain);
  if (ec != std::errc{} || end != view.data() + view.size() || domain > kMaxDomainId) {
    throw std::invalid_argument("RESPGATE_DDS_DOMAIN must be a domain id 0.." + std::to_string(kMaxDomainId) +
                                ", got '" + std::string(view) + "'");
  }
  return domain;
}

Participant::Participant(Partition partition, dds_domainid_t domain) : partition_(std::move(partition)) {
  if (domain == DDS_DOMAIN_DEFAULT) domain = domain_from_env();
  entity_ = Entity(check(dds_create_participant(domain, nullptr, nullptr), "dds_create_participant"));
  const QosPtr q = qos::partition(partition_.name());
  publisher_ = Entity(check(dds_create_publisher(entity_.get(), q.get(), nullptr), "dds_create_publisher"));
  subscriber_ = Entity(check(dds_create_subscriber(entity_.get(), q.get(), nullptr), "dds_create_subscriber"));
}

}  // namespace respgate::ipc
