#!/bin/sh
# docker-compose.yml's mosquitto service (profile mqtt): a broker as a plant's is, no anonymous clients,
# one user `plclab` whose password is made at the first start (random, in the mqtt-secret volume, 0600)
# and kept there for the runtime's [mqtt] password_file. There is no default password.
set -eu
secret=/run/plclab/mqtt/password
umask 077
if [ ! -s "$secret" ]; then
    head -c 18 /dev/urandom | base64 | tr -d '\n/+=' >"$secret"
    echo >>"$secret"
fi
printf 'plclab:%s\n' "$(cat "$secret")" >/mosquitto/passwd
mosquitto_passwd -U /mosquitto/passwd
chown mosquitto /mosquitto/passwd
cat >/mosquitto/mosquitto.conf <<CONF
listener 1883 0.0.0.0
allow_anonymous false
password_file /mosquitto/passwd
persistence false
log_dest stdout
CONF
exec mosquitto -c /mosquitto/mosquitto.conf
