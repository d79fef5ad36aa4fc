// palm's check of a participant's DDS-Security files with OpenSSL (the library both vendors'
// plugins use), before the participant is made.

#include "palm/transport/security.h"

#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <filesystem>
#include <memory>
#include <set>

namespace palm::transport {
namespace {

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
template <class T, void (*Free)(T*)>
using Owned = std::unique_ptr<T, Deleter<T, Free>>;
void FreeBio(BIO* b) {
  BIO_free(b);
}
using Bio = Owned<BIO, FreeBio>;
using Cert = Owned<X509, X509_free>;
using Key = Owned<EVP_PKEY, EVP_PKEY_free>;
using Store = Owned<X509_STORE, X509_STORE_free>;
using StoreCtx = Owned<X509_STORE_CTX, X509_STORE_CTX_free>;
using Pkcs7 = Owned<PKCS7, PKCS7_free>;
using Crl = Owned<X509_CRL, X509_CRL_free>;

// The reason of the newest OpenSSL error (and the queue emptied), or "".
std::string OpenSslReason() {
  const unsigned long e = ERR_peek_last_error();
  ERR_clear_error();
  if (e == 0) return "";
  const char* reason = ERR_reason_error_string(e);
  return reason != nullptr ? reason : "error " + std::to_string(e);
}

Bio Open(const std::string& path, const char* what) {
  Bio bio(BIO_new_file(path.c_str(), "r"));
  if (!bio) throw SecurityError(std::string("cannot read the ") + what + " " + path);
  return bio;
}

Cert ReadCert(const std::string& path, const char* what) {
  Bio bio = Open(path, what);
  Cert cert(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (!cert) {
    throw SecurityError(std::string("the ") + what + " " + path + " is not a PEM certificate (" +
                        OpenSslReason() + ")");
  }
  return cert;
}

// A store that trusts `ca` alone.
Store TrustOnly(X509* ca) {
  Store store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca) != 1) {
    throw SecurityError("OpenSSL could not make a certificate store (" + OpenSslReason() + ")");
  }
  return store;
}

// The document's signature verifies against the permissions CA, with the content as signed;
// returns the content.
std::string VerifySigned(const std::string& path, const char* what, X509* permissions_ca,
                         const std::string& ca_path) {
  Bio in = Open(path, what);
  BIO* content_raw = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content_raw));
  Bio content(content_raw);
  if (!p7) {
    throw SecurityError(std::string("the ") + what + " " + path +
                        " is not an S/MIME signed document (" + OpenSslReason() + ")");
  }
  Store store = TrustOnly(permissions_ca);
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    throw SecurityError(std::string("the ") + what + " " + path +
                        " does not verify against the permissions CA " + ca_path + " (" +
                        OpenSslReason() + "): changed after signing, or signed by another CA");
  }
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string();
}

// A distinguished name as its sorted "KEY=value" attributes ("CN=palm_world,O=palm" and the
// certificate's subject compare equal whatever their order, as both vendors compare them).
std::set<std::string> Attributes(const std::string& dn) {
  std::set<std::string> out;
  std::size_t from = 0;
  while (from <= dn.size()) {
    std::size_t to = dn.find(',', from);
    if (to == std::string::npos) to = dn.size();
    std::string a = dn.substr(from, to - from);
    a.erase(0, a.find_first_not_of(" \t\n"));
    a.erase(a.find_last_not_of(" \t\n") + 1);
    if (!a.empty()) out.insert(a);
    from = to + 1;
  }
  return out;
}

std::set<std::string> Attributes(X509_NAME* name) {
  std::set<std::string> out;
  for (int i = 0; i < X509_NAME_entry_count(name); ++i) {
    X509_NAME_ENTRY* e = X509_NAME_get_entry(name, i);
    const char* key = OBJ_nid2sn(OBJ_obj2nid(X509_NAME_ENTRY_get_object(e)));
    const ASN1_STRING* value = X509_NAME_ENTRY_get_data(e);
    out.insert(std::string(key) + "=" +
               std::string(reinterpret_cast<const char*>(ASN1_STRING_get0_data(value)),
                           static_cast<std::size_t>(ASN1_STRING_length(value))));
  }
  return out;
}

// Some grant of the permissions names the certificate's subject.
void CheckGrantFor(X509* cert, const std::string& permissions, const std::string& path,
                   const std::string& cert_path) {
  const std::set<std::string> subject = Attributes(X509_get_subject_name(cert));
  const std::string open = "<subject_name>", close = "</subject_name>";
  std::string granted;
  for (std::size_t at = permissions.find(open); at != std::string::npos;
       at = permissions.find(open, at + 1)) {
    const std::size_t begin = at + open.size(), end = permissions.find(close, begin);
    if (end == std::string::npos) break;
    const std::string dn = permissions.substr(begin, end - begin);
    if (Attributes(dn) == subject) return;
    granted += (granted.empty() ? "'" : ", '") + dn + "'";
  }
  std::string mine;
  for (const std::string& a : subject) mine += (mine.empty() ? "" : ",") + a;
  throw SecurityError("the permissions " + path + " grant " +
                      (granted.empty() ? std::string("no subject") : granted) +
                      ", not the subject of the certificate " + cert_path + " (" + mine + ")");
}

std::string Existing(const std::filesystem::path& p, const char* what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) {
    throw SecurityError(std::string("no ") + what + " " + p.string());
  }
  return std::filesystem::absolute(p, ec).string();
}

}  // namespace

SecurityFiles ResolveSecurityFiles(const SecurityOptions& o) {
  std::error_code ec;
  const std::filesystem::path dir(o.dir);
  if (!std::filesystem::is_directory(dir, ec)) {
    throw SecurityError("no security directory " + o.dir +
                        " (make one with deploy/security/make_pki.sh DIR)");
  }
  if (o.identity.empty()) throw SecurityError("no identity given for " + o.dir);
  const std::filesystem::path mine = dir / o.identity;
  if (!std::filesystem::is_directory(mine, ec)) {
    throw SecurityError("no identity '" + o.identity + "' in " + o.dir + " (expected the folder " +
                        mine.string() + ")");
  }
  SecurityFiles f;
  f.identity_ca = Existing(dir / "identity_ca.pem", "identity CA");
  f.permissions_ca = Existing(dir / "permissions_ca.pem", "permissions CA");
  f.governance = Existing(dir / "governance.p7s", "signed governance");
  f.certificate = Existing(mine / "cert.pem", "certificate");
  f.private_key = Existing(mine / "key.pem", "private key");
  f.permissions = Existing(mine / "permissions.p7s", "signed permissions");
  if (std::filesystem::exists(dir / "identity_crl.pem", ec)) {
    f.crl = Existing(dir / "identity_crl.pem", "revocation list");
  }
  return f;
}

void CheckSecurityFiles(const SecurityFiles& f) {
  Cert identity_ca = ReadCert(f.identity_ca, "identity CA");
  Cert permissions_ca = ReadCert(f.permissions_ca, "permissions CA");
  Cert cert = ReadCert(f.certificate, "certificate");

  Bio key_bio = Open(f.private_key, "private key");
  Key key(PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr));
  if (!key) {
    throw SecurityError("the private key " + f.private_key + " is not a PEM key (" +
                        OpenSslReason() + ")");
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    ERR_clear_error();
    throw SecurityError("the private key " + f.private_key + " is not the key of the certificate " +
                        f.certificate);
  }

  Store store = TrustOnly(identity_ca.get());
  if (!f.crl.empty()) {
    Bio crl_bio = Open(f.crl, "revocation list");
    Crl crl(PEM_read_bio_X509_CRL(crl_bio.get(), nullptr, nullptr, nullptr));
    if (!crl) {
      throw SecurityError("the revocation list " + f.crl + " is not a PEM CRL (" + OpenSslReason() +
                          ")");
    }
    if (X509_STORE_add_crl(store.get(), crl.get()) != 1) {
      throw SecurityError("OpenSSL could not use the revocation list " + f.crl + " (" +
                          OpenSslReason() + ")");
    }
    X509_STORE_set_flags(store.get(), X509_V_FLAG_CRL_CHECK);
  }
  StoreCtx ctx(X509_STORE_CTX_new());
  if (!ctx || X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) != 1) {
    throw SecurityError("OpenSSL could not verify " + f.certificate + " (" + OpenSslReason() + ")");
  }
  if (X509_verify_cert(ctx.get()) != 1) {
    const int e = X509_STORE_CTX_get_error(ctx.get());
    ERR_clear_error();
    const bool crl = e == X509_V_ERR_CERT_REVOKED || e == X509_V_ERR_CRL_HAS_EXPIRED ||
                     e == X509_V_ERR_CRL_NOT_YET_VALID || e == X509_V_ERR_CRL_SIGNATURE_FAILURE ||
                     e == X509_V_ERR_UNABLE_TO_GET_CRL;
    const std::string why =
        crl ? "by the revocation list " + f.crl +
                  (e == X509_V_ERR_CERT_REVOKED ? ""
                                                : ": make it again with deploy/security/revoke.sh")
        : e == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY ||
                e == X509_V_ERR_CERT_SIGNATURE_FAILURE ||
                e == X509_V_ERR_UNABLE_TO_VERIFY_LEAF_SIGNATURE
            ? "not signed by the identity CA " + f.identity_ca
            : "refused against the identity CA " + f.identity_ca;
    throw SecurityError("the certificate " + f.certificate + ": " +
                        X509_verify_cert_error_string(e) + " (" + why + ")");
  }

  VerifySigned(f.governance, "governance", permissions_ca.get(), f.permissions_ca);
  const std::string permissions =
      VerifySigned(f.permissions, "permissions", permissions_ca.get(), f.permissions_ca);
  CheckGrantFor(cert.get(), permissions, f.permissions, f.certificate);
}

}  // namespace palm::transport
