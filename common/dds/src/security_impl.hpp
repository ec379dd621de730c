#pragma once
/// Internal to common/dds: what node.cpp needs to make a participant secure.
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <string>

namespace neuroservo::dds::detail {

/// Checks `dir` (check_security_dir) and the participant's discovery, then sets the PKI-DH,
/// Access-Permissions and AES-GCM-GMAC properties from its files. Throws std::runtime_error for a
/// limit of Fast DDS 2.9.1 (a discovery server client) instead of a participant that fails later.
void apply_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& dir);

/// Why Fast DDS may have refused the credentials in `dir`, checked with OpenSSL as Fast DDS does
/// (the certificate against the identity CA, its key, both documents' signatures against the
/// permissions CA, the permissions' subject against the certificate's DN); "" when none of these
/// fails. Fast DDS 2.9.1 logs nothing for some of them (a subject mismatch), so the error says it.
std::string diagnose_credentials(const std::string& dir);

/// Starts keeping Fast DDS's security error log (process-wide, once), so a refused participant or
/// entity can say why in its exception rather than only on stdout.
void capture_security_log();

/// The security errors Fast DDS logged since the last call (flushed first), joined by "; ";
/// empty when none.
std::string take_security_errors();

}  // namespace neuroservo::dds::detail
