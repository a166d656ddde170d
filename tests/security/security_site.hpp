#pragma once
// A fresh site PKI per test run (scripts/site-pki.sh in a temporary folder) and child
// processes that run under one of its identities: CYCLONEDDS_URI = the project's loopback
// configuration + the identity's security.xml + a discovery tag of this test process, and a
// domain of its own (RESPGATE_DDS_DOMAIN). The test process itself starts no DDS.
#include "tests/integration/daemon_process.hpp"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

namespace respgate::test {

// CYCLONEDDS_URI and RESPGATE_DDS_DOMAIN of a child: the loopback configuration, the
// identity's security.xml ("" : unsecured), a discovery tag and a domain of this process.
inline std::vector<std::string> isolated_env(const std::string& loopback_uri, const std::string& security_xml_path) {
  std::string uri = loopback_uri;
  if (!security_xml_path.empty()) uri += ",file://" + security_xml_path;
  uri += ",<Discovery><Tag>test_security_" + std::to_string(::getpid()) + "</Tag></Discovery>";
  return {"CYCLONEDDS_URI=" + uri, "RESPGATE_DDS_DOMAIN=" + std::to_string(20 + ::getpid() % 60)};
}

// The loopback configuration of this test (CTest's CYCLONEDDS_URI), removed from the
// environment so that children get only the one isolated_env gives them.
inline std::string take_loopback_uri() {
  static const std::string uri = [] {
    const char* u = std::getenv("CYCLONEDDS_URI");
    std::string v = (u != nullptr && *u != '\0') ? u : RESPGATE_TEST_LOOPBACK_URI;
    ::unsetenv("CYCLONEDDS_URI");
    return v;
  }();
  return uri;
}

class SecuritySite {
 public:
  // Rooms room1 and room2; another CA's PKI (room1); an expired console-room1.
  SecuritySite() {
    loopback_uri_ = take_loopback_uri();
    dir_ = temp_path("pki");
    std::filesystem::remove_all(dir_);
    const std::string script = source_dir() + "/scripts/site-pki.sh";
    run("bash " + script + " " + dir_ + "/site room1 room2 >" + dir_ + ".log 2>&1");
    run("bash " + script + " " + dir_ + "/other room1 >>" + dir_ + ".log 2>&1");
    run("bash " + source_dir() + "/tests/security/make_expired_identity.sh " + dir_ + "/site console-room1 " + dir_ +
        "/expired >>" + dir_ + ".log 2>&1");
  }
  ~SecuritySite() { std::filesystem::remove_all(dir_); }

  std::string security_xml(const std::string& identity) const { return dir_ + "/site/" + identity + "/security.xml"; }
  std::string other_ca_xml(const std::string& identity) const { return dir_ + "/other/" + identity + "/security.xml"; }
  std::string expired_xml() const { return dir_ + "/expired/security.xml"; }

  // The environment of a child: secured by security_xml ("" for an unsecured participant).
  std::vector<std::string> env(const std::string& security_xml_path) const {
    return isolated_env(loopback_uri_, security_xml_path);
  }

 private:
  static void run(const std::string& command) {
    if (std::system(command.c_str()) != 0) throw std::runtime_error("failed: " + command);
  }
  std::string loopback_uri_;
  std::string dir_;
};

inline const SecuritySite& site() {
  static const SecuritySite s;
  return s;
}

}  // namespace respgate::test
