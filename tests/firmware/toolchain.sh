#!/usr/bin/env bash
# Make sure the on-target toolchain is present: the Arm bare-metal gcc, newlib (with its
# semihosting "rdimon" specs) and QEMU's Arm system emulator, all Debian packages.
# Installs what is missing with apt-get (one `apt-get update`, then the packages).
# Exit 0: everything is there. Exit 3: something is missing and could not be installed;
# the last line printed names it.
set -u

missing() {
  local m=()
  command -v arm-none-eabi-gcc >/dev/null 2>&1 || m+=(gcc-arm-none-eabi)
  # newlib ships rdimon.specs; without it gcc prints the bare name back
  if ! command -v arm-none-eabi-gcc >/dev/null 2>&1 \
     || [ ! -f "$(arm-none-eabi-gcc -print-file-name=rdimon.specs)" ]; then
    m+=(libnewlib-arm-none-eabi)
  fi
  command -v qemu-system-arm >/dev/null 2>&1 || m+=(qemu-system-arm)
  echo "${m[@]:-}"
}

need=$(missing)
[ -z "$need" ] && exit 0

if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  echo "firmware: installing $need (apt-get)" >&2
  # another agent or CI step may hold the dpkg lock: wait for it rather than fail
  apt_opts=(-o DPkg::Lock::Timeout=600 -q)
  if DEBIAN_FRONTEND=noninteractive apt-get "${apt_opts[@]}" update >/dev/null 2>&1 \
     && DEBIAN_FRONTEND=noninteractive apt-get "${apt_opts[@]}" install -y \
        --no-install-recommends $need >/dev/null 2>&1; then
    need=$(missing)
  fi
  [ -z "$need" ] && exit 0
  echo "firmware: apt-get could not install: $need"
elif ! command -v apt-get >/dev/null 2>&1; then
  echo "firmware: missing $need, and there is no apt-get to install them"
else
  echo "firmware: missing $need; installing them needs root (apt-get install $need)"
fi
exit 3
