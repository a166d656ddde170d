#!/usr/bin/env bash
# scripts/site-pki.sh: the files of every identity, signatures that verify against the CA,
# the grants' subjects as the certificates carry them (RFC 2253), least-privilege grants, and
# idempotence: a second run with one more room adds it and changes nothing that existed.
#   test_site_pki.sh SOURCE_DIR
set -u
src=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/respgate-pki-test.XXXXXX") || exit 1
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
ok() { echo "ok:   $*"; }
pki=$work/site

bash "$src/scripts/site-pki.sh" "$pki" room1 >"$work/run1.log" 2>&1 || { cat "$work/run1.log"; fail "first run"; exit 1; }
snapshot() { (cd "$pki" && find . -type f | sort | xargs md5sum); }
before=$(snapshot)

check_identity() {
  local id=$1 d=$pki/$1
  for f in key.pem cert.pem identity_ca.pem governance.p7s permissions.p7s security.xml; do
    [ -s "$d/$f" ] || fail "$id: $f missing"
  done
  [ "$(stat -c %a "$d/key.pem")" = 600 ] || fail "$id: key.pem is not mode 600"
  openssl verify -CAfile "$pki/ca/ca_cert.pem" "$d/cert.pem" >/dev/null 2>&1 || fail "$id: certificate does not verify"
  for doc in governance permissions; do
    openssl smime -verify -in "$d/$doc.p7s" -CAfile "$pki/ca/ca_cert.pem" -out /dev/null >/dev/null 2>&1 ||
      fail "$id: $doc.p7s signature does not verify"
  done
  local subject
  subject=$(openssl x509 -in "$d/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  [ "$subject" = "CN=$id,O=respgate" ] || fail "$id: subject '$subject'"
  grep -q "<subject_name>$subject</subject_name>" "$d/permissions.p7s" || fail "$id: grant subject differs from the certificate"
  grep -q "<default>DENY</default>" "$d/permissions.p7s" || fail "$id: not default DENY"
  grep -q "file:$d/cert.pem" "$d/security.xml" || fail "$id: security.xml does not point at its certificate"
  ok "$id: files, signatures, subject $subject"
}
for id in monitor daemon-room1 linac-room1 console-room1; do check_identity "$id"; done

gov=$pki/daemon-room1/governance.p7s
for want in "<allow_unauthenticated_participants>false" "<enable_join_access_control>true" \
            "<discovery_protection_kind>ENCRYPT" "<liveliness_protection_kind>ENCRYPT" \
            "<data_protection_kind>ENCRYPT" "<metadata_protection_kind>ENCRYPT"; do
  grep -q "$want" "$gov" || fail "governance lacks $want"
done
ok "governance"

# Least privilege, as text: what each grant publishes.
pubs() { sed -n '/<publish>/,/<\/publish>/p' "$pki/$1/permissions.xml" | grep -o 'respgate_v1_[A-Za-z]*\|respgate\.[A-Za-z0-9*._-]*' | tr '\n' ' '; }
[ -z "$(pubs monitor)" ] || fail "monitor publishes: $(pubs monitor)"
[ -z "$(pubs linac-room1)" ] || fail "linac publishes: $(pubs linac-room1)"
[ "$(pubs console-room1)" = "respgate_v1_Command respgate_v1_Disarm respgate.room1 " ] || fail "console publishes: $(pubs console-room1)"
grep -q "<partition>respgate.\*</partition>" "$pki/monitor/permissions.xml" || fail "monitor does not read every room"
ok "grants"

bash "$src/scripts/site-pki.sh" "$pki" room1 room2 >"$work/run2.log" 2>&1 || { cat "$work/run2.log"; fail "second run"; }
after=$(snapshot)
removed_or_changed=$(comm -23 <(echo "$before" | sort) <(echo "$after" | sort))
[ -z "$removed_or_changed" ] && ok "second run kept every existing file" || fail "second run changed: $removed_or_changed"
for id in daemon-room2 linac-room2 console-room2; do check_identity "$id"; done
grep -q "issued" "$work/run2.log" && ! grep -q "issued daemon-room1\|new CA" "$work/run2.log" ||
  fail "second run re-issued something: $(cat "$work/run2.log")"

bash "$src/scripts/site-pki.sh" "$pki" 'room*' >/dev/null 2>&1 && fail "a wildcard room name was accepted" || ok "wildcard room refused"

[ "$failures" -eq 0 ] && { echo "PASS"; exit 0; }
echo "$failures failure(s)"
exit 1
