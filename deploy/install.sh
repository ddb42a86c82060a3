#!/usr/bin/env bash
# Installs the rangedik daemon as a systemd service: builds the release binary, creates the
# `rangedik` user and group, installs the binary, the config and the unit, and starts it.
# Run from the repository root as root: sudo bash deploy/install.sh
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "$(id -u)" -ne 0 ]; then
  echo "run as root (sudo bash deploy/install.sh)" >&2
  exit 1
fi

cargo build --release --locked -p rangedik
install -m 0755 target/release/rangedik /usr/local/bin/rangedik

getent group rangedik >/dev/null || groupadd --system rangedik
id -u rangedik >/dev/null 2>&1 || useradd --system --gid rangedik --no-create-home --shell /usr/sbin/nologin rangedik

install -d -m 0755 /etc/rangedik /etc/rangedik/robots
[ -f /etc/rangedik/server.toml ] || install -m 0644 deploy/server.toml /etc/rangedik/server.toml
install -m 0644 config/robots/*.toml config/robots/*.urdf /etc/rangedik/robots/

install -m 0644 deploy/rangedik.service /etc/systemd/system/rangedik.service
systemctl daemon-reload
systemctl enable --now rangedik.service
systemctl --no-pager status rangedik.service || true
echo "Clients of the daemon must run as a user in group 'rangedik' or with access to /dev/shm/iox2_*."
