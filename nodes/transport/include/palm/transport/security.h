#pragma once

// DDS-Security for palm's participants: the files of one identity in a deployment directory made
// by deploy/security/make_pki.sh, and palm's own check of them before a vendor sees them (so that
// an expired, wrongly signed or tampered file is refused with one clear line on either vendor).

#include <stdexcept>
#include <string>

namespace palm::transport {

/// A participant's security: the deployment directory and the identity in it ("world",
/// "finger_2", ...). Empty `dir`: no security (the participant is unauthenticated).
struct SecurityOptions {
  std::string dir;
  std::string identity;
  bool enabled() const { return !dir.empty(); }
};

/// The absolute paths of one identity's files.
struct SecurityFiles {
  std::string identity_ca;     // DIR/identity_ca.pem
  std::string permissions_ca;  // DIR/permissions_ca.pem
  std::string governance;      // DIR/governance.p7s
  std::string certificate;     // DIR/<identity>/cert.pem
  std::string private_key;     // DIR/<identity>/key.pem
  std::string permissions;     // DIR/<identity>/permissions.p7s
  std::string crl;             // DIR/identity_crl.pem, "" when the deployment has none
};

/// A refusal of palm's security set-up: a missing, expired, wrongly signed or tampered file, or
/// a vendor's security plugins that refused the participant. Nodes end with kSecurityExitCode.
class SecurityError : public std::runtime_error {
 public:
  explicit SecurityError(const std::string& what) : std::runtime_error("security: " + what) {}
};
inline constexpr int kSecurityExitCode = 3;

/// The files of `options.identity` in `options.dir` (made absolute). Throws SecurityError when the
/// directory or a file is missing.
SecurityFiles ResolveSecurityFiles(const SecurityOptions& options);

/// Checks the files as the vendors' plugins will, with OpenSSL, now: the certificate is signed by
/// the identity CA, valid today and not revoked (when the deployment has a revocation list: signed
/// by the identity CA and not expired), the private key is the certificate's, governance and
/// permissions are S/MIME documents signed by the permissions CA whose content is unchanged, and
/// a grant of the permissions names the certificate's subject.
/// Throws SecurityError naming the file and what is wrong with it.
void CheckSecurityFiles(const SecurityFiles& files);

}  // namespace palm::transport
