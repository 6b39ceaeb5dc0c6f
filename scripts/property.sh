#!/usr/bin/env bash
# Runs N property cases (random variations of both scenarios, tests/property.rs):
#   bash scripts/property.sh 300
set -euo pipefail
cd "$(dirname "$0")/.."
PROPERTY_CASES="${1:-200}" cargo test --release --locked --test lib random_variations -- --nocapture
