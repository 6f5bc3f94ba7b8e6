#!/usr/bin/env bash
# CTest `paper_summary`: reruns the paper-sec4 study without figures into a temporary
# directory (every run SUMMARY.md needs, ~10 s) and checks SUMMARY.md and the numbers the docs
# quote against those runs (tests/paper_summary_check.py).
# Usage: tests/paper_summary_test.sh FORMPURSUIT_BINARY SOURCE_DIR
set -euo pipefail
bin="$1" root="$2"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
FORMPURSUIT_BIN="$bin" "$root/studies/paper-sec4/run" --no-figures "$tmp" > "$tmp/run.log" 2>&1 \
  || { cat "$tmp/run.log"; echo "FAIL: studies/paper-sec4/run --no-figures failed"; exit 1; }
python3 "$root/tests/paper_summary_check.py" "$tmp" "$root"
