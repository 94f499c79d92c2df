#!/usr/bin/env bash
# The README's main command: set up, build, and run the demo tree on the simulated dVRK.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release --bin reel
exec ./target/release/reel run trees/demo.yaml "$@"
