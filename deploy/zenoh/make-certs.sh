#!/usr/bin/env bash
# A private CA, a router certificate and a service certificate for router-tls.json5.
# Usage: deploy/zenoh/make-certs.sh [router-hostname]
set -euo pipefail
host=${1:-robot.local}
out=$(dirname "$0")/certs
mkdir -p "$out" && cd "$out"
openssl req -x509 -newkey rsa:2048 -nodes -days 365 -subj "/CN=hri-ca" -keyout ca-key.pem -out ca.pem
for who in router service; do
  cn=$([ $who = router ] && echo "$host" || echo biron-service)
  openssl req -newkey rsa:2048 -nodes -subj "/CN=$cn" -keyout $who-key.pem -out $who.csr
  printf "subjectAltName=DNS:%s,DNS:localhost,IP:127.0.0.1\n" "$cn" > $who.ext
  openssl x509 -req -in $who.csr -CA ca.pem -CAkey ca-key.pem -CAcreateserial -days 365 \
    -extfile $who.ext -out $who.pem
  rm $who.csr $who.ext
done
echo "certificates in $out"
