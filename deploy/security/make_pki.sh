#!/usr/bin/env bash
# Makes the DDS-Security PKI of one palm deployment with OpenSSL, into the directory given:
#
#   identity_ca.pem            the identity CA's certificate (it signs every node's certificate)
#   identity_crl.pem           the identity CA's revocation list (empty; deploy/security/revoke.sh
#                              DIR ROLE revokes a node's certificate)
#   permissions_ca.pem         the permissions CA's certificate (it signs governance and permissions)
#   governance.xml, .p7s       the domain's rules, and the same signed (S/MIME, clear text)
#   <role>/cert.pem, key.pem   a node's identity: CN=palm_<role>, O=palm (EC prime256v1)
#   <role>/permissions.xml, .p7s   what that node may publish and subscribe, and the same signed
#   ca/                        the two CAs' private keys (keep them off the robot)
#
# Roles: world, planner, coordinator, finger_0 .. finger_<N-1>, monitor, recorder, replay. A node
# started with --security DIR uses DIR/<its role>/ and the three documents at the top.
#
# What each role may do (every rule within the domain range given; anything else is denied):
#   world        writes palm/object/state; palm/finger/joint_state in every finger's partition
#   planner      writes palm/object/wrench and palm/object/reference
#   coordinator  writes palm/finger/command in every finger's partition, and palm/grasp/feasibility
#   finger_<i>   writes palm/finger/{state,actuation,descriptor} in the partition palm_finger_<i>
#                only; reads palm/finger/{command,joint_state,descriptor} in that partition only,
#                and palm/object/state
#   monitor, recorder   read every topic (both partitions), write nothing
#   replay       writes every topic (it replays recordings: a privileged tool, keep it off a hand
#                in use)
# world, planner and coordinator read every topic; every role except monitor and recorder writes
# palm/diagnostics. A finger's certificate for id 2 cannot publish as finger 3: palm puts every
# per-finger stream in the finger's own DDS partition (palm_finger_<id>), and finger 2's
# permissions name that partition only, so a writer of finger 3's partition is refused by its own
# access control and by every peer's.
#
# Test material (--bad): bad/<kind>/ is a whole deployment directory (the same CAs and governance)
# holding one flawed finger_0: expired (certificate valid 2020-01-01..02), wrong_ca (certificate
# signed by another CA), tampered (permissions.p7s edited after signing: finger_0 made finger_*),
# not_yet_valid (certificate valid from 2090), other_permissions (finger_0's certificate with
# finger_1's permissions, both valid: the subjects differ, which only the vendor's plugin checks),
# revoked (a certificate of the identity CA listed in its revocation list, bad/revoked/identity_crl.pem).
set -euo pipefail

usage() {
  cat <<EOF
usage: $0 DIR [--fingers N] [--protection sign|encrypt|none] [--days D] [--domains MIN-MAX] [--bad]
  DIR               where to write (created; must be empty or absent)
  --fingers N       finger identities 0..N-1 (default 8)
  --protection P    per-topic data and metadata protection, and discovery/liveliness protection
                    (sign: SIGN everywhere; encrypt: ENCRYPT everywhere; none: topic data in clear,
                    discovery and liveliness still SIGNed). Default sign.
  --days D          validity of certificates and permissions from today (default 365)
  --domains A-B     DDS domain ids the governance and permissions cover (default 0-230)
  --bad             also make the flawed identities of bad/ (for tests)
EOF
}

[[ $# -ge 1 ]] || { usage >&2; exit 2; }
case "$1" in -h|--help) usage; exit 0 ;; esac
OUT=$1; shift
FINGERS=8 PROTECTION=sign DAYS=365 DOMAIN_MIN=0 DOMAIN_MAX=230 BAD=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --fingers) FINGERS=${2:?}; shift 2 ;;
    --protection) PROTECTION=${2:?}; shift 2 ;;
    --days) DAYS=${2:?}; shift 2 ;;
    --domains) DOMAIN_MIN=${2%-*}; DOMAIN_MAX=${2#*-}; shift 2 ;;
    --bad) BAD=1; shift ;;
    *) echo "make_pki.sh: unknown option '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
is_count() { [[ $1 =~ ^[0-9]+$ ]] && (( $1 >= $2 && $1 <= $3 )); }
is_count "$FINGERS" 1 1024 || { echo "make_pki.sh: --fingers must be 1..1024" >&2; exit 2; }
(( BAD == 0 || FINGERS >= 2 )) || { echo "make_pki.sh: --bad needs --fingers 2 or more" >&2; exit 2; }
is_count "$DAYS" 1 36500 || { echo "make_pki.sh: --days must be 1..36500" >&2; exit 2; }
is_count "$DOMAIN_MIN" 0 230 && is_count "$DOMAIN_MAX" "$DOMAIN_MIN" 230 ||
  { echo "make_pki.sh: --domains must be MIN-MAX within 0-230" >&2; exit 2; }
case "$PROTECTION" in
  sign) TOPIC_KIND=SIGN DISCOVERY_KIND=SIGN ;;
  encrypt) TOPIC_KIND=ENCRYPT DISCOVERY_KIND=ENCRYPT ;;
  none) TOPIC_KIND=NONE DISCOVERY_KIND=SIGN ;;
  *) echo "make_pki.sh: --protection must be sign, encrypt or none" >&2; exit 2 ;;
esac
command -v openssl >/dev/null || { echo "make_pki.sh: openssl not found (apt-get install openssl)" >&2; exit 2; }
if [[ -e $OUT && -n $(ls -A "$OUT") ]]; then
  echo "make_pki.sh: $OUT is not empty: refusing to overwrite a deployment's keys" >&2; exit 2
fi
mkdir -p "$OUT/ca"
chmod 700 "$OUT/ca"
OUT=$(cd "$OUT" && pwd)

NOT_BEFORE=$(date -u +%Y%m%d%H%M%SZ)
NOT_AFTER=$(date -u -d "+$DAYS days" +%Y%m%d%H%M%SZ)
XML_NOT_BEFORE=$(date -u +%Y-%m-%dT%H:%M:%S)
XML_NOT_AFTER=$(date -u -d "+$DAYS days" +%Y-%m-%dT%H:%M:%S)

# A CA of its own for each: `openssl ca` (not `x509 -req`) so that validity dates can be given.
make_ca() {  # name subject
  local dir=$OUT/ca/$1
  mkdir -p "$dir/issued"
  : >"$dir/index.txt"
  echo 1000 >"$dir/serial"
  echo 1000 >"$dir/crlnumber"
  cat >"$dir/openssl.cnf" <<EOF
[ca]
default_ca = palm_ca
[palm_ca]
dir = $dir
database = \$dir/index.txt
new_certs_dir = \$dir/issued
serial = \$dir/serial
crlnumber = \$dir/crlnumber
default_crl_days = $DAYS
certificate = \$dir/cert.pem
private_key = \$dir/key.pem
default_md = sha256
policy = palm_policy
unique_subject = no
copy_extensions = none
email_in_dn = no
[palm_policy]
organizationName = supplied
commonName = supplied
[node_ext]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
[req]
distinguished_name = dn
[dn]
[ca_ext]
basicConstraints = critical, CA:TRUE
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
subjectKeyIdentifier = hash
EOF
  openssl ecparam -name prime256v1 -genkey -noout -out "$dir/key.pem" 2>/dev/null
  openssl req -new -x509 -config "$dir/openssl.cnf" -extensions ca_ext -key "$dir/key.pem" \
    -subj "$2" -days "$DAYS" -sha256 -out "$dir/cert.pem"
}

# A node's key and certificate, signed by CA $1, valid $3 .. $4 (openssl ca dates).
issue() {  # ca subject_cn dest_dir start end
  local ca=$OUT/ca/$1 dest=$3
  mkdir -p "$dest"
  openssl ecparam -name prime256v1 -genkey -noout -out "$dest/key.pem" 2>/dev/null
  chmod 600 "$dest/key.pem"
  openssl req -new -config "$ca/openssl.cnf" -key "$dest/key.pem" -subj "/O=palm/CN=$2" \
    -out "$dest/req.csr"
  openssl ca -batch -notext -config "$ca/openssl.cnf" -extensions node_ext \
    -startdate "$4" -enddate "$5" -in "$dest/req.csr" -out "$dest/cert.pem" 2>/dev/null
  rm "$dest/req.csr"
}

sign_doc() {  # xml p7s
  openssl smime -sign -text -in "$1" -out "$2" -signer "$OUT/ca/permissions/cert.pem" \
    -inkey "$OUT/ca/permissions/key.pem"
}

domains_xml() {
  echo "<domains><id_range><min>$DOMAIN_MIN</min><max>$DOMAIN_MAX</max></id_range></domains>"
}

make_ca identity "/O=palm/CN=palm identity CA"
make_ca permissions "/O=palm/CN=palm permissions CA"
cp "$OUT/ca/identity/cert.pem" "$OUT/identity_ca.pem"
openssl ca -gencrl -config "$OUT/ca/identity/openssl.cnf" -out "$OUT/identity_crl.pem" 2>/dev/null
cp "$OUT/ca/permissions/cert.pem" "$OUT/permissions_ca.pem"

cat >"$OUT/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- palm: made by deploy/security/make_pki.sh (protection: $PROTECTION) -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $(domains_xml)
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>$DISCOVERY_KIND</discovery_protection_kind>
      <liveliness_protection_kind>$DISCOVERY_KIND</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$TOPIC_KIND</metadata_protection_kind>
          <data_protection_kind>$TOPIC_KIND</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign_doc "$OUT/governance.xml" "$OUT/governance.p7s"

# --- permissions --------------------------------------------------------------------------------

# One <publish> or <subscribe> rule: kind, partition ("" = the default partition), topics...
rule() {
  local kind=$1 partition=$2; shift 2
  echo "        <$kind>"
  echo "          <topics>"
  for t in "$@"; do echo "            <topic>$t</topic>"; done
  echo "          </topics>"
  if [[ -n $partition ]]; then
    echo "          <partitions><partition>$partition</partition></partitions>"
  fi
  echo "        </$kind>"
}

ALL_TOPICS=(palm/object/state palm/object/reference palm/object/wrench palm/finger/descriptor
            palm/finger/command palm/finger/state palm/finger/actuation palm/finger/joint_state
            palm/diagnostics palm/grasp/feasibility)
read_everything() {
  rule subscribe "" "${ALL_TOPICS[@]}"
  rule subscribe "palm_finger_*" "${ALL_TOPICS[@]}"
}

rules_of() {  # role
  case "$1" in
    world)
      rule publish "" palm/object/state palm/diagnostics
      rule publish "palm_finger_*" palm/finger/joint_state
      read_everything ;;
    planner)
      rule publish "" palm/object/wrench palm/object/reference palm/diagnostics
      read_everything ;;
    coordinator)
      rule publish "" palm/diagnostics palm/grasp/feasibility
      rule publish "palm_finger_*" palm/finger/command
      read_everything ;;
    finger_*)
      local p="palm_finger_${1#finger_}"
      rule publish "" palm/diagnostics
      rule publish "$p" palm/finger/state palm/finger/actuation palm/finger/descriptor
      rule subscribe "" palm/object/state
      rule subscribe "$p" palm/finger/command palm/finger/joint_state palm/finger/descriptor ;;
    monitor|recorder)
      read_everything ;;
    replay)
      rule publish "" "${ALL_TOPICS[@]}"
      rule publish "palm_finger_*" "${ALL_TOPICS[@]}"
      read_everything ;;
  esac
}

permissions_xml() {  # role not_before not_after
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- palm: made by deploy/security/make_pki.sh: what palm_$1 may publish and subscribe -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="palm_$1">
      <subject_name>CN=palm_$1,O=palm</subject_name>
      <validity><not_before>$2</not_before><not_after>$3</not_after></validity>
      <allow_rule>
        $(domains_xml)
$(rules_of "$1")
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

make_node() {  # role dest_dir [ca start end]
  local role=$1 dest=$2 ca=${3:-identity} start=${4:-$NOT_BEFORE} end=${5:-$NOT_AFTER}
  issue "$ca" "palm_$role" "$dest" "$start" "$end"
  permissions_xml "$role" "$XML_NOT_BEFORE" "$XML_NOT_AFTER" >"$dest/permissions.xml"
  sign_doc "$dest/permissions.xml" "$dest/permissions.p7s"
}

ROLES=(world planner coordinator monitor recorder replay)
for ((i = 0; i < FINGERS; i++)); do ROLES+=("finger_$i"); done
for role in "${ROLES[@]}"; do make_node "$role" "$OUT/$role"; done

if [[ $BAD == 1 ]]; then
  make_ca rogue "/O=palm/CN=palm identity CA"  # the same name as the real one: only the key differs
  for kind in expired wrong_ca tampered not_yet_valid other_permissions revoked; do
    d=$OUT/bad/$kind
    mkdir -p "$d"
    cp "$OUT/identity_ca.pem" "$OUT/permissions_ca.pem" "$OUT/governance.p7s" "$d/"
  done
  make_node finger_0 "$OUT/bad/expired/finger_0" identity 20200101000000Z 20200102000000Z
  make_node finger_0 "$OUT/bad/not_yet_valid/finger_0" identity 20900101000000Z 20900102000000Z
  make_node finger_0 "$OUT/bad/wrong_ca/finger_0" rogue
  make_node finger_0 "$OUT/bad/revoked/finger_0"
  bash "$(dirname "${BASH_SOURCE[0]}")/revoke.sh" "$OUT" bad/revoked/finger_0 >/dev/null
  cp "$OUT/identity_crl.pem" "$OUT/bad/revoked/"
  cp -r "$OUT/finger_0" "$OUT/bad/tampered/finger_0"
  cp -r "$OUT/finger_0" "$OUT/bad/other_permissions/finger_0"
  cp "$OUT/finger_1/permissions.xml" "$OUT/finger_1/permissions.p7s" "$OUT/bad/other_permissions/finger_0/"
  sed -i 's/<partition>palm_finger_0</<partition>palm_finger_*</' \
    "$OUT/bad/tampered/finger_0/permissions.p7s"
  grep -q 'palm_finger_\*' "$OUT/bad/tampered/finger_0/permissions.p7s" ||
    { echo "make_pki.sh: could not tamper with the permissions" >&2; exit 1; }
fi

echo "make_pki.sh: ${#ROLES[@]} identities in $OUT (protection $PROTECTION, valid $DAYS days)"
