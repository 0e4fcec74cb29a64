#!/usr/bin/env bash
# Installs what scripts/vcan-vm.sh needs to run a command with a real vcan0:
# QEMU, Debian's stock kernel (which ships the can, can-raw and vcan modules), can-utils,
# busybox-static (for vng's initramfs) and virtme-ng (the `vng` command). Idempotent and quiet: each step is skipped when already done.
# Needs root (apt-get). Recipe: ../shared/vcan-vm.md.
set -euo pipefail

log() { echo "vcan-setup: $*" >&2; }

if [ "$(id -u)" -ne 0 ]; then
    log "must run as root (apt-get install)"
    exit 2
fi

need_apt=()
command -v qemu-system-x86_64 >/dev/null 2>&1 || need_apt+=(qemu-system-x86)
command -v candump >/dev/null 2>&1 || need_apt+=(can-utils)
ls /boot/vmlinuz-* >/dev/null 2>&1 || need_apt+=(linux-image-amd64)
# virtme-ng builds its initramfs from a statically linked busybox (not in the recipe of
# ../shared/vcan-vm.md, but vng refuses to boot Debian's kernel without it).
dpkg-query -W -f='${Status}' busybox-static 2>/dev/null | grep -q "ok installed" ||
    need_apt+=(busybox-static)

if [ ${#need_apt[@]} -gt 0 ]; then
    log "installing ${need_apt[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >/dev/null
    apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi

if ! command -v vng >/dev/null 2>&1; then
    log "installing virtme-ng (pip)"
    if python3 -m pip install -q --root-user-action=ignore virtme-ng 2>/dev/null; then
        # pyenv and similar need a rehash before the new console script resolves.
        if command -v pyenv >/dev/null 2>&1; then pyenv rehash; fi
    else
        # A Debian system Python refuses pip installs (PEP 668): use a venv of its own.
        log "pip refused; installing virtme-ng into /opt/virtme-ng (venv)"
        python3 -m venv /opt/virtme-ng >/dev/null 2>&1 || {
            apt-get install -y -qq --no-install-recommends python3-venv >/dev/null
            python3 -m venv /opt/virtme-ng
        }
        /opt/virtme-ng/bin/pip install -q virtme-ng
        ln -sf /opt/virtme-ng/bin/vng /usr/local/bin/vng
    fi
fi

command -v vng >/dev/null 2>&1 || { log "vng not on PATH after install"; exit 1; }
log "ready: $(qemu-system-x86_64 --version | head -1); kernel $(ls /boot/vmlinuz-* | sort -V | tail -1)"
