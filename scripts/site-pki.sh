#!/usr/bin/env bash
# site-pki.sh OUTDIR ROOM [ROOM...]: the DDS Security PKI of a respgate site (openssl only).
#
# Makes (or completes) OUTDIR/ca/ (the site CA: ca_key.pem stays here, never on a host) and,
# per identity, OUTDIR/IDENTITY/ holding everything that identity's host needs:
#   identity_ca.pem    the site CA's certificate (identity CA and permissions CA)
#   key.pem, cert.pem  the identity's private key (mode 600) and certificate
#   governance.p7s     the site governance, signed by the CA (same for every identity)
#   permissions.p7s    this identity's grant only, signed by the CA
#   security.xml       a Cyclone configuration holding only <Security>, to compose as
#                      CYCLONEDDS_URI=file://NET.xml,file://OUTDIR/IDENTITY/security.xml
# Identities: daemon-ROOM, linac-ROOM, console-ROOM for every ROOM, and monitor.
# Each room's topics live in the DDS partition respgate.ROOM (ipc/participant.hpp).
#
# Idempotent: an existing CA, key and certificate are kept (so running it again with more
# rooms adds them and every existing identity stays valid); governance and permissions are
# signed again only when their text changes.
#
# Environment:
#   PKI_ORG        O= of every subject (default respgate)
#   PKI_CA_DAYS    validity of a new CA certificate (default 7300, 20 years)
#   PKI_DAYS       validity of a new identity certificate and its grant (default 3650, 10
#                  years; the grant never outlives the certificate)
#   PKI_HOST_DIR   the folder an identity's files will be in on its host, for the file: URIs
#                  of security.xml, e.g. /etc/respgate/identity (the systemd units' path);
#                  default: OUTDIR/IDENTITY as an absolute path (tests, one-host setups)
#   PKI_DOMAINS    DDS domain ids the governance and grants cover, "MIN-MAX" (default 0-230)
set -euo pipefail

usage() {
  echo "usage: $0 OUTDIR ROOM [ROOM...]   (ROOM: letters, digits, '_', '-' and '.', at most 63)" >&2
  exit 2
}
[ $# -ge 2 ] || usage
outdir=$1
shift
rooms=("$@")
for r in "${rooms[@]}"; do
  [[ "$r" =~ ^[A-Za-z0-9_.-]{1,63}$ ]] || { echo "site-pki: invalid room name '$r'" >&2; usage; }
done

org=${PKI_ORG:-respgate}
ca_days=${PKI_CA_DAYS:-7300}
days=${PKI_DAYS:-3650}
domains=${PKI_DOMAINS:-0-230}
[[ "$domains" =~ ^([0-9]+)-([0-9]+)$ ]] || { echo "site-pki: PKI_DOMAINS must be MIN-MAX" >&2; exit 2; }
dmin=${BASH_REMATCH[1]}
dmax=${BASH_REMATCH[2]}
command -v openssl >/dev/null || { echo "site-pki: openssl not found" >&2; exit 1; }

mkdir -p "$outdir/ca"
outdir=$(cd "$outdir" && pwd)
ca_key=$outdir/ca/ca_key.pem
ca_cert=$outdir/ca/ca_cert.pem
umask 077

# ---- the CA ---------------------------------------------------------------------------
if [ ! -s "$ca_key" ] || [ ! -s "$ca_cert" ]; then
  [ ! -e "$ca_cert" ] || { echo "site-pki: $ca_cert without its key: refusing to replace the CA" >&2; exit 1; }
  openssl ecparam -name prime256v1 -genkey -noout -out "$ca_key"
  openssl req -x509 -new -key "$ca_key" -sha256 -days "$ca_days" -subj "/O=$org/CN=$org site CA" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -out "$ca_cert"  # digitalSignature: the CA S/MIME-signs governance and permissions itself
  echo "site-pki: new CA $(openssl x509 -in "$ca_cert" -noout -subject -nameopt RFC2253)"
fi

# ---- XML documents ----------------------------------------------------------------------
domains_xml="<domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>"

governance_xml() {
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- respgate site governance: only authenticated participants with a grant join; discovery,
     liveliness and every topic's data and metadata are encrypted and signed. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domains_xml
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
}

# topics_block publish|subscribe PARTITION TOPIC...
topics_block() {
  local kind=$1 partition=$2
  shift 2
  echo "        <$kind>"
  echo "          <topics>"
  for t in "$@"; do echo "            <topic>respgate_v1_$t</topic>"; done
  echo "          </topics>"
  echo "          <partitions><partition>$partition</partition></partitions>"
  echo "        </$kind>"
}

# rules IDENTITY: the allow rules of one identity (least privilege; everything else denied).
rules() {
  local id=$1 room p
  case $id in
    daemon-*)
      room=${id#daemon-}; p=respgate.$room
      topics_block publish "$p" GatingDecision RespiratorySample DaemonStatus CommandAck
      # its own room's status and decisions: a second daemon of the same room is detected
      topics_block subscribe "$p" Command Disarm DaemonStatus GatingDecision ;;
    linac-*)
      room=${id#linac-}; p=respgate.$room
      topics_block subscribe "$p" GatingDecision DaemonStatus ;;
    console-*)
      room=${id#console-}; p=respgate.$room
      topics_block publish "$p" Command Disarm
      topics_block subscribe "$p" CommandAck DaemonStatus GatingDecision RespiratorySample ;;
    monitor)
      # every room: the wildcard matches any respgate.ROOM partition, now and later
      topics_block subscribe "respgate.*" GatingDecision RespiratorySample DaemonStatus CommandAck ;;
  esac
}

# iso_date "openssl date": the ISO 8601 UTC form the permissions' validity wants.
iso_date() { date -u -d "$1" +%Y-%m-%dT%H:%M:%S; }

permissions_xml() {
  local id=$1 subject=$2 not_before=$3 not_after=$4
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$id">
      <subject_name>$subject</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        $domains_xml
$(rules "$id")
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

security_xml() {
  local dir=${PKI_HOST_DIR:-$outdir/$1}
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- DDS Security of identity $1 only; compose with a network configuration:
     CYCLONEDDS_URI=file://NET.xml,file://$dir/security.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <Security>
      <Authentication>
        <Library path="dds_security_auth" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:$dir/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:$dir/cert.pem</IdentityCertificate>
        <PrivateKey>file:$dir/key.pem</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="dds_security_ac" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:$dir/identity_ca.pem</PermissionsCA>
        <Governance>file:$dir/governance.p7s</Governance>
        <Permissions>file:$dir/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="dds_security_crypto" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
EOF
}

# sign_if_changed TEXT_FILE P7S_FILE: S/MIME-signs the document by the CA when it changed.
sign_if_changed() {
  local new=$1 xml=${2%.p7s}.xml p7s=$2
  if [ -s "$p7s" ] && [ -f "$xml" ] && cmp -s "$new" "$xml"; then
    rm -f "$new"
    return
  fi
  mv "$new" "$xml"
  openssl smime -sign -in "$xml" -text -out "$p7s" -signer "$ca_cert" -inkey "$ca_key"
}

# write_if_changed NEW_FILE TARGET
write_if_changed() {
  if [ -f "$2" ] && cmp -s "$1" "$2"; then rm -f "$1"; else mv "$1" "$2"; fi
}

governance_xml >"$outdir/ca/governance.new"
sign_if_changed "$outdir/ca/governance.new" "$outdir/ca/governance.p7s"

# ---- identities -------------------------------------------------------------------------
issue_identity() {
  local id=$1 dir=$outdir/$1
  mkdir -p "$dir"
  if [ -s "$dir/key.pem" ] && [ -s "$dir/cert.pem" ] &&
     openssl verify -CAfile "$ca_cert" "$dir/cert.pem" >/dev/null 2>&1; then
    :  # kept: still valid under this CA
  else
    openssl ecparam -name prime256v1 -genkey -noout -out "$dir/key.pem"
    openssl req -new -key "$dir/key.pem" -subj "/O=$org/CN=$id" -out "$dir/cert.csr"
    local ext=$dir/cert.ext
    printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' >"$ext"
    openssl x509 -req -in "$dir/cert.csr" -CA "$ca_cert" -CAkey "$ca_key" -sha256 -days "$days" \
      -set_serial "0x$(openssl rand -hex 16)" -extfile "$ext" -out "$dir/cert.pem" 2>/dev/null
    rm -f "$dir/cert.csr" "$ext"
    echo "site-pki: issued $id"
  fi
  chmod 600 "$dir/key.pem"
  cp "$ca_cert" "$dir/identity_ca.new"
  write_if_changed "$dir/identity_ca.new" "$dir/identity_ca.pem"
  cp "$outdir/ca/governance.p7s" "$dir/governance.new"
  write_if_changed "$dir/governance.new" "$dir/governance.p7s"
  # The grant's subject exactly as the certificate carries it (RFC 2253, no spaces), valid
  # exactly as long as the certificate.
  local subject not_before not_after
  subject=$(openssl x509 -in "$dir/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  not_before=$(iso_date "$(openssl x509 -in "$dir/cert.pem" -noout -startdate | sed 's/^notBefore=//')")
  not_after=$(iso_date "$(openssl x509 -in "$dir/cert.pem" -noout -enddate | sed 's/^notAfter=//')")
  permissions_xml "$id" "$subject" "$not_before" "$not_after" >"$dir/permissions.new"
  sign_if_changed "$dir/permissions.new" "$dir/permissions.p7s"
  security_xml "$id" >"$dir/security.new"
  write_if_changed "$dir/security.new" "$dir/security.xml"
  chmod 644 "$dir"/*.pem "$dir"/*.p7s "$dir"/*.xml
  chmod 600 "$dir/key.pem"
  chmod 755 "$dir"
}

identities=(monitor)
for r in "${rooms[@]}"; do identities+=("daemon-$r" "linac-$r" "console-$r"); done
for id in "${identities[@]}"; do issue_identity "$id"; done
chmod 755 "$outdir"
echo "site-pki: $outdir: CA and ${#identities[@]} identities (${identities[*]})"
