#!/usr/bin/env bash
# Installs the rangedik daemon as a systemd service: builds the release binary, creates the
# service user and group, installs the binary, the config and the unit, and starts it.
#
#   sudo bash deploy/install.sh                      # dedicated user and group `rangedik`
#   sudo RANGEDIK_USER=robot bash deploy/install.sh  # run as the user your control processes use
#
# iceoryx2 0.10 creates its shared memory and service files readable and writable by their owner
# only, so the daemon and its clients must run as the same user: either run your control
# processes as `rangedik` (e.g. `User=rangedik` in their units), or install the daemon as their
# user with RANGEDIK_USER. (iceoryx2's `dev_permissions` feature opens them to every user instead;
# only for a trusted single-user machine, and both daemon and clients must be built with it.)
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "$(id -u)" -ne 0 ]; then
  echo "run as root (sudo bash deploy/install.sh)" >&2
  exit 1
fi

cargo build --release --locked -p rangedik
install -m 0755 target/release/rangedik /usr/local/bin/rangedik

user="${RANGEDIK_USER:-rangedik}"
if [ "$user" = rangedik ]; then
  getent group rangedik >/dev/null || groupadd --system rangedik
  id -u rangedik >/dev/null 2>&1 || useradd --system --gid rangedik --no-create-home --shell /usr/sbin/nologin rangedik
elif ! id -u "$user" >/dev/null 2>&1; then
  echo "RANGEDIK_USER=$user: no such user" >&2
  exit 1
fi
group="$(id -gn "$user")"

install -d -m 0755 /etc/rangedik /etc/rangedik/robots
[ -f /etc/rangedik/server.toml ] || install -m 0644 deploy/server.toml /etc/rangedik/server.toml
install -m 0644 config/robots/*.toml config/robots/*.urdf /etc/rangedik/robots/

sed -e "s/^User=rangedik$/User=$user/" -e "s/^Group=rangedik$/Group=$group/" \
  deploy/rangedik.service > /etc/systemd/system/rangedik.service
chmod 0644 /etc/systemd/system/rangedik.service
systemctl daemon-reload
systemctl enable --now rangedik.service
systemctl --no-pager status rangedik.service || true
echo "rangedik runs as $user:$group. Its clients must run as user $user too (iceoryx2 0.10's shared memory is owner-only)."
