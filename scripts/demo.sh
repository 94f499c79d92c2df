#!/usr/bin/env bash
# The README's main command: set up, build, and run the needle-pickup tree on the simulated
# dVRK (Easy setup), printing what happens. Extra arguments go to `reel run` (e.g. --watch,
# --time-scale 1, --scene scenes/hard-7.yaml, --trace trace.jsonl).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo build --release --bin reel
exec ./target/release/reel run trees/needle_pickup.yaml --scene scenes/easy-7.yaml "$@"
