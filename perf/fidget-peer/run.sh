#!/usr/bin/env bash
# Builds and runs the Fidget peer benchmark in release mode.
# Usage: bash perf/fidget-peer/run.sh [options]   (--help lists them)
# It is its own cargo workspace with its own target/ directory, so this does
# not touch the root workspace's build.
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release --manifest-path Cargo.toml
exec ./target/release/fidget-peer "$@"
