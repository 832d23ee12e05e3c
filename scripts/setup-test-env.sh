#!/usr/bin/env bash
# Installs what the tests need besides Rust: a Python virtual environment (.venv) with the
# interop peers (Eclipse Cyclone DDS, the mcap readers/writers), and iproute2/util-linux for
# the network-namespace harness. Idempotent: does nothing when already up to date.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
req="$root/tests/python/requirements.txt"
venv="$root/.venv"
stamp="$venv/.requirements.sha256"

if ! command -v ip >/dev/null || ! command -v unshare >/dev/null; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    apt-get update -qq && apt-get install -y -qq iproute2 util-linux >/dev/null
  else
    echo "need 'ip' (iproute2) and 'unshare' (util-linux) for the DDS test harness" >&2; exit 1
  fi
fi

# The all-MiniLM-L6-v2 files text_to_motion's tests need (cached; a no-op when present).
"$root/scripts/fetch-text-encoder.sh"

want="$(sha256sum "$req" | cut -d' ' -f1)"
if [ -x "$venv/bin/python" ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check -r "$req"
"$venv/bin/python" -c "import cyclonedds.domain, mcap.reader, mcap_ros2.decoder, zstandard, numpy"
echo "$want" > "$stamp"
echo "test environment ready in $venv" >&2
