#!/usr/bin/env bash
# Sets up everything this stack needs on a Debian 12 machine, idempotently:
# Debian packages, loopback multicast for LCM (only when LCM's self-test needs
# it), bigger UDP receive buffers, and the virtual environment in .venv.
# Safe to run again and again; each step is skipped when already done.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
VENV=${CHAIR_VENV:-$ROOT/.venv}

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
    echo "setup: need root for: $*" >&2; return 1; fi; }

# lcm-spy: liblcm-java + libjchart2d-java; lcm-gen -j needs a JDK to build the
# types jar; python3-apriltag is the tag detector and brings libapriltag3,
# whose apriltag_to_image draws the tag bitmaps the simulator puts on walls;
# gcc builds the simulator's C ray caster on first use (sim/native.py).
PACKAGES=(liblcm-java libjchart2d-java openjdk-17-jdk-headless python3-apriltag
          python3-venv python3-dev xvfb espeak-ng iproute2 procps gcc)
missing=()
for p in "${PACKAGES[@]}"; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing Debian packages: ${missing[*]}"
    as_root apt-get update -q
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -q --no-install-recommends "${missing[@]}"
else
    echo "setup: Debian packages present (${#PACKAGES[@]})"
fi

# LCM's documentation recommends a few MB of UDP receive buffer; with the
# default 208 KB camera images at 30 Hz are mostly lost.
for key in net.core.rmem_max net.core.rmem_default; do
    cur=$(sysctl -n "$key" 2>/dev/null || echo 0)
    if [ "$cur" -lt 8388608 ]; then
        as_root sysctl -q -w "$key=8388608" >/dev/null && echo "setup: set $key=8388608 (was $cur)" || echo "setup: could not raise $key" >&2
    fi
done

if [ ! -x "$VENV/bin/python" ]; then
    echo "setup: creating $VENV from /usr/bin/python3 (with Debian's site packages, for apriltag)"
    /usr/bin/python3 -m venv --system-site-packages "$VENV"
fi
stamp="$VENV/.chair-installed"
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    echo "setup: installing the project into $VENV (editable, with test extras)"
    "$VENV/bin/python" -m pip install -q --upgrade pip
    "$VENV/bin/python" -m pip install -q -e ".[test]"
    touch "$stamp"
else
    echo "setup: $VENV up to date with pyproject.toml"
fi

# LCM over UDP multicast needs a multicast route. Try LCM's own loopback
# self-test first; only when it fails, configure loopback multicast as the LCM
# documentation says.
if ! "$VENV/bin/python" deploy/lcm_selftest.py; then
    echo "setup: LCM self-test failed; configuring loopback multicast:"
    echo "  ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo"
    as_root ip link set lo multicast on
    as_root ip route replace 224.0.0.0/4 dev lo
    "$VENV/bin/python" deploy/lcm_selftest.py || { echo "setup: LCM self-test still fails" >&2; exit 1; }
else
    echo "setup: LCM multicast self-test passed"
fi
echo "setup: ready ($VENV)"
