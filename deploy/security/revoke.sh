#!/usr/bin/env bash
# Revokes one node's certificate in a deployment made by deploy/security/make_pki.sh: the identity
# CA lists it in DIR/identity_crl.pem (written again). palm's nodes check the list before they
# start (a revoked identity is refused with "certificate revoked", on either vendor), and Cyclone
# DDS's authentication plugin refuses a revoked peer in the handshake; Fast DDS 2.9 has no
# revocation list, so a Fast DDS node does not refuse a peer that skips palm's own check. Copy the
# new list to every host of the deployment.
#
#   bash deploy/security/revoke.sh DIR ROLE      (ROLE: world, finger_2, ..., as in DIR/ROLE/)
set -euo pipefail
[[ $# -eq 2 ]] || { echo "usage: $0 DIR ROLE" >&2; exit 2; }
dir=$1 role=$2
cnf=$dir/ca/identity/openssl.cnf
[[ -f $cnf ]] || { echo "revoke.sh: $dir is not a deployment of make_pki.sh (no $cnf)" >&2; exit 2; }
[[ -f $dir/$role/cert.pem ]] || { echo "revoke.sh: no certificate $dir/$role/cert.pem" >&2; exit 2; }
openssl ca -config "$cnf" -revoke "$dir/$role/cert.pem" -crl_reason keyCompromise 2>/dev/null
openssl ca -gencrl -config "$cnf" -out "$dir/identity_crl.pem" 2>/dev/null
echo "revoke.sh: $role revoked; $dir/identity_crl.pem lists $(openssl crl -in "$dir/identity_crl.pem" -noout -text | grep -c 'Serial Number') certificate(s)"
