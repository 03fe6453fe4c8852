#!/bin/sh
# Every scenario of the paper at its default settings, one CLI call each (laws for figures 2 and 4b).
# Usage: time bench/all_scenarios.sh [TENDON]   (default target/release/tendon; writes into out/)
set -e
cd "$(dirname "$0")/.."
tendon=${1:-./target/release/tendon}
for f in scenarios/fig*.toml; do
  case "$f" in
    *fig2*|*fig4b*) "$tendon" laws "$f" ;;
    *) "$tendon" run "$f" --force ;;
  esac
done > /dev/null
