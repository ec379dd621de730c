#pragma once
/// @file security.hpp
/// DDS Security (OMG DDS-Security 1.1, the builtin plugins of Fast DDS 2.9.1: PKI-DH
/// authentication, Access-Permissions access control, AES-GCM-GMAC cryptography) for a `Node`.
/// A secure participant reads its credentials from one directory, made per service by
/// deploy/security/make-credentials (docs/security.md); the file names are fixed so a launcher
/// only hands each service its directory.
#include <array>
#include <string>
#include <string_view>

namespace neuroservo::dds {

/// The files of a credentials directory (all PEM or S/MIME, as Fast DDS reads them).
struct SecurityFiles {
  static constexpr std::string_view identity_ca = "identity_ca.pem";    ///< CA of identities
  static constexpr std::string_view certificate = "cert.pem";           ///< this participant
  static constexpr std::string_view private_key = "key.pem";            ///< its private key
  static constexpr std::string_view permissions_ca = "permissions_ca.pem";  ///< signs the docs
  static constexpr std::string_view governance = "governance.p7s";     ///< signed governance
  static constexpr std::string_view permissions = "permissions.p7s";   ///< signed permissions
  static constexpr std::array<std::string_view, 6> all{identity_ca,    certificate, private_key,
                                                       permissions_ca, governance,  permissions};
};

/// The environment variable naming a service's credentials directory (`neuroservo launch
/// --secure` sets it per service); empty or unset: a plain participant.
inline constexpr const char* kSecurityEnv = "NEUROSERVO_DDS_SECURITY";

/// `requested` when not empty, else $NEUROSERVO_DDS_SECURITY, else "" (no security).
std::string resolve_security_dir(const std::string& requested);

/// Throws std::runtime_error naming the directory and every missing file (and how to make them)
/// when `dir` is not a complete credentials directory.
void check_security_dir(const std::string& dir);

}  // namespace neuroservo::dds
