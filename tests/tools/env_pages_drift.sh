#!/usr/bin/env bash
# tools/update_env_pages.sh --check fails, naming the page, on a copy of docs/envs/ whose
# generated block was edited by hand, which lacks a page, or whose page lost its markers; and
# the update mode repairs the edited block.
# Usage: env_pages_drift.sh SURGYM SOURCE_DIR WORK_DIR
set -euo pipefail
surgym=$1 src=$2 work=$3/env_pages_drift
script=$src/tools/update_env_pages.sh
rm -rf "$work" && cp -r "$src/docs/envs" "$work"

expect_failure() {  # expect_failure WHAT PATTERN: --check on the copy must exit 1 and say PATTERN
  local out rc=0
  out=$("$script" --check "$surgym" "$work" 2>&1) || rc=$?
  [ "$rc" -eq 1 ] || { echo "$1: expected exit 1, got $rc: $out"; exit 1; }
  grep -qE -- "$2" <<<"$out" || { echo "$1: expected '$2' in: $out"; exit 1; }
}

"$script" --check "$surgym" "$work"
sed -i 's/^| max episode steps | 200 /| max episode steps | 300 /' "$work/Fixture-v0.md"
expect_failure "edited block" "Fixture-v0.md: the describe-env block differs from 'surgym describe-env Fixture-v0 --markdown'; run tools/update_env_pages.sh"
"$script" "$surgym" "$work" >/dev/null
"$script" --check "$surgym" "$work"
sed -i '/^<!-- describe-env: end -->$/d' "$work/ColonNav-v0.md"
expect_failure "no end marker" "ColonNav-v0.md: needs the lines"
rm "$work/ColonNavSafe-v0.md"
expect_failure "missing page" "ColonNavSafe-v0.md: missing: registered env ColonNavSafe-v0 has no page"
echo "the check caught an edited block, a lost marker and a missing page"
