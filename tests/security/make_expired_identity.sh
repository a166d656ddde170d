#!/usr/bin/env bash
# make_expired_identity.sh PKI IDENTITY OUTDIR: a copy of PKI/IDENTITY whose certificate (same
# subject, same CA, a new key) expired long ago, for the security tests. Governance and
# permissions are the identity's own (valid): only the certificate's validity is wrong.
set -euo pipefail
pki=$(cd "$1" && pwd)
id=$2
out=$3
rm -rf "$out"
mkdir -p "$out/ca"
out=$(cd "$out" && pwd)
cp "$pki/$id"/identity_ca.pem "$pki/$id"/governance.p7s "$pki/$id"/permissions.p7s "$out/"
subject=$(openssl x509 -in "$pki/$id/cert.pem" -noout -subject -nameopt compat | sed 's/^subject=//')
openssl ecparam -name prime256v1 -genkey -noout -out "$out/key.pem"
openssl req -new -key "$out/key.pem" -subj "$subject" -out "$out/ca/req.csr"
: >"$out/ca/index.txt"
cat >"$out/ca/ca.cnf" <<CNF
[ ca ]
default_ca = expired
[ expired ]
database = $out/ca/index.txt
new_certs_dir = $out/ca
serial = $out/ca/serial
default_md = sha256
policy = any
unique_subject = no
[ any ]
organizationName = optional
commonName = supplied
CNF
echo 01 >"$out/ca/serial"
openssl ca -batch -config "$out/ca/ca.cnf" -cert "$pki/ca/ca_cert.pem" -keyfile "$pki/ca/ca_key.pem" \
  -preserveDN -notext -startdate 20200101000000Z -enddate 20200102000000Z \
  -in "$out/ca/req.csr" -out "$out/cert.pem" 2>/dev/null
sed "s|$pki/$id/|$out/|g" "$pki/$id/security.xml" >"$out/security.xml"
