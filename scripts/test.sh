#!/usr/bin/env bash
# The project's test command: installs the test peers (Python venv with Cyclone DDS and the
# MCAP readers), builds the workspace, and runs every test. Tests that open DDS put
# themselves in a private network namespace (see libs/runtime/src/netns.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-test-env.sh
# Build everything first: the end-to-end tests run the `wia` binary, and cargo cannot fetch
# crates from inside a network namespace.
cargo build --workspace --release --all-targets
cargo nextest run --workspace --release --no-fail-fast "$@"
