#include "neuroservo/dds/security.hpp"

#include <fastdds/dds/log/Log.hpp>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <vector>

#include "security_impl.hpp"

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;

namespace neuroservo::dds {

std::string resolve_security_dir(const std::string& requested) {
  if (!requested.empty()) return requested;
  if (const char* env = std::getenv(kSecurityEnv); env && *env) return env;
  return {};
}

void check_security_dir(const std::string& dir) {
  if (!fs::is_directory(dir)) {
    throw std::runtime_error("DDS Security credentials directory '" + dir +
                             "' does not exist (make one per service with "
                             "deploy/security/make-credentials)");
  }
  std::string missing;
  for (auto f : SecurityFiles::all) {
    if (!fs::is_regular_file(fs::path(dir) / f)) missing += (missing.empty() ? "" : ", ") + std::string(f);
  }
  if (!missing.empty()) {
    throw std::runtime_error("DDS Security credentials directory '" + dir + "' lacks " + missing +
                             " (make them with deploy/security/make-credentials)");
  }
}

namespace detail {

namespace {

std::mutex log_mutex;
std::vector<std::string> security_errors;

/// Keeps the errors of Fast DDS's security plugins (categories SECURITY*); the default stdout
/// consumer stays, so they are still printed.
struct SecurityLogKeeper : fdds::LogConsumer {
  void Consume(const fdds::Log::Entry& e) override {
    if (e.kind != fdds::Log::Kind::Error || !e.context.category) return;
    if (std::string_view(e.context.category).find("SECURITY") == std::string_view::npos) return;
    std::lock_guard lock(log_mutex);
    std::string m = e.message;
    while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
    if (security_errors.size() < 16) security_errors.push_back(m);
  }
};

std::string file_url(const std::string& dir, std::string_view file) {
  return "file://" + fs::absolute(fs::path(dir) / file).string();
}

}  // namespace

namespace {

// OpenSSL handles freed on scope exit.
struct BioFree { void operator()(BIO* b) const { BIO_free(b); } };
struct X509Free { void operator()(X509* x) const { X509_free(x); } };
struct StoreFree { void operator()(X509_STORE* s) const { X509_STORE_free(s); } };
struct CtxFree { void operator()(X509_STORE_CTX* c) const { X509_STORE_CTX_free(c); } };
struct Pkcs7Free { void operator()(PKCS7* p) const { PKCS7_free(p); } };
struct KeyFree { void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); } };
using Bio = std::unique_ptr<BIO, BioFree>;

std::string openssl_error() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "no detail";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return buf;
}

std::unique_ptr<X509, X509Free> read_cert(const fs::path& p) {
  Bio in(BIO_new_file(p.c_str(), "r"));
  return std::unique_ptr<X509, X509Free>(in ? PEM_read_bio_X509(in.get(), nullptr, nullptr, nullptr)
                                            : nullptr);
}

std::unique_ptr<X509_STORE, StoreFree> store_of(const fs::path& ca) {
  std::unique_ptr<X509_STORE, StoreFree> store(X509_STORE_new());
  auto cert = read_cert(ca);
  if (!cert || !store || X509_STORE_add_cert(store.get(), cert.get()) != 1) return nullptr;
  return store;
}

std::string rfc2253(X509_NAME* name) {
  Bio out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), name, 0, XN_FLAG_RFC2253);
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(out.get(), &mem);
  return mem ? std::string(mem->data, mem->length) : std::string();
}

/// The verified content of a signed document, or nullopt with `why` set.
std::optional<std::string> verified(const fs::path& doc, X509_STORE* store, std::string& why) {
  Bio in(BIO_new_file(doc.c_str(), "r"));
  BIO* content = nullptr;
  std::unique_ptr<PKCS7, Pkcs7Free> p7(in ? SMIME_read_PKCS7(in.get(), &content) : nullptr);
  Bio content_owner(content);
  if (!p7) {
    why = doc.filename().string() + " is no S/MIME signed document (" + openssl_error() + ")";
    return std::nullopt;
  }
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store, content, out.get(), PKCS7_TEXT) != 1) {
    why = doc.filename().string() + " does not verify against " +
          std::string(SecurityFiles::permissions_ca) +
          ": it was edited after signing, or signed by another CA (" + openssl_error() + ")";
    return std::nullopt;
  }
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(out.get(), &mem);
  return mem ? std::string(mem->data, mem->length) : std::string();
}

}  // namespace

std::string diagnose_credentials(const std::string& dir) {
  const fs::path d(dir);
  auto cert = read_cert(d / SecurityFiles::certificate);
  if (!cert) return std::string(SecurityFiles::certificate) + " is no PEM certificate";
  auto id_store = store_of(d / SecurityFiles::identity_ca);
  if (!id_store) return std::string(SecurityFiles::identity_ca) + " is no PEM certificate";
  std::unique_ptr<X509_STORE_CTX, CtxFree> ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), id_store.get(), cert.get(), nullptr);
  if (X509_verify_cert(ctx.get()) != 1) {
    return std::string(SecurityFiles::certificate) + " is not signed by " +
           std::string(SecurityFiles::identity_ca) + " (" +
           X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())) + ")";
  }
  {
    Bio in(BIO_new_file((d / SecurityFiles::private_key).c_str(), "r"));
    std::unique_ptr<EVP_PKEY, KeyFree> key(
        in ? PEM_read_bio_PrivateKey(in.get(), nullptr, nullptr, nullptr) : nullptr);
    if (!key || X509_check_private_key(cert.get(), key.get()) != 1)
      return std::string(SecurityFiles::private_key) + " is not the key of " +
             std::string(SecurityFiles::certificate);
  }
  auto perm_store = store_of(d / SecurityFiles::permissions_ca);
  if (!perm_store) return std::string(SecurityFiles::permissions_ca) + " is no PEM certificate";
  std::string why;
  if (!verified(d / SecurityFiles::governance, perm_store.get(), why)) return why;
  const auto perms = verified(d / SecurityFiles::permissions, perm_store.get(), why);
  if (!perms) return why;
  const std::string dn = rfc2253(X509_get_subject_name(cert.get()));
  const auto a = perms->find("<subject_name>"), b = perms->find("</subject_name>");
  if (a != std::string::npos && b != std::string::npos) {
    const std::string subject = perms->substr(a + 14, b - a - 14);
    if (subject != dn)
      return std::string(SecurityFiles::permissions) + " grants subject '" + subject +
             "', not the certificate's DN '" + dn +
             "' (RFC 2253: the certificate's attributes in reverse order)";
  }
  return {};
}

void capture_security_log() {
  static std::once_flag once;
  std::call_once(once, [] { fdds::Log::RegisterConsumer(std::make_unique<SecurityLogKeeper>()); });
}

std::string take_security_errors() {
  fdds::Log::Flush();
  std::lock_guard lock(log_mutex);
  std::string out;
  for (const auto& m : security_errors) out += (out.empty() ? "" : "; ") + m;
  security_errors.clear();
  return out;
}

void apply_security(fdds::DomainParticipantQos& qos, const std::string& dir) {
  check_security_dir(dir);
  using eprosima::fastrtps::rtps::DiscoveryProtocol_t;
  const auto protocol = qos.wire_protocol().builtin.discovery_config.discoveryProtocol;
  const char* server_env = std::getenv("ROS_DISCOVERY_SERVER");
  if (protocol != DiscoveryProtocol_t::SIMPLE || (server_env && *server_env)) {
    // 2.9.1 would authenticate the server's clients over a discovery it cannot protect; Fast DDS
    // supports secure discovery servers from 2.10 on.
    throw std::runtime_error(
        "DDS Security with a discovery server needs Fast DDS >= 2.10 (this is 2.9.1): use "
        "SIMPLE (multicast) discovery for secure participants" +
        std::string(server_env && *server_env ? " and unset ROS_DISCOVERY_SERVER" : "") +
        " (credentials " + dir + ")");
  }
  capture_security_log();
  auto& p = qos.properties().properties();
  p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file_url(dir, SecurityFiles::identity_ca));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate",
                 file_url(dir, SecurityFiles::certificate));
  p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file_url(dir, SecurityFiles::private_key));
  p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca",
                 file_url(dir, SecurityFiles::permissions_ca));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance",
                 file_url(dir, SecurityFiles::governance));
  p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions",
                 file_url(dir, SecurityFiles::permissions));
  p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace detail
}  // namespace neuroservo::dds
