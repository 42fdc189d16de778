#!/usr/bin/env bash
# Builds and runs the mesher peer benchmark (spheretrace-mesh against
# Fidget's mesher) in release mode.
# Usage: bash perf/fidget-peer/mesh.sh [options]   (--help lists them)
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release --manifest-path Cargo.toml --bin mesh
exec ./target/release/mesh "$@"
