#!/bin/sh
# Every scenario of the paper at its default settings, one CLI call each (laws for figures 2 and 4b).
# Usage: time bench/all_scenarios.sh   (after cargo build --release; writes into out/)
set -e
cd "$(dirname "$0")/.."
for f in scenarios/fig*.toml; do
  case "$f" in
    *fig2*|*fig4b*) ./target/release/tendon laws "$f" ;;
    *) ./target/release/tendon run "$f" --force ;;
  esac
done > /dev/null
