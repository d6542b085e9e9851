#!/usr/bin/env bash
# Every repository file a command's help names (a sweep file: any *.toml; a model, a properties
# file: under benchmarks/, models/, tools/, docs/) must exist: users copy the examples as they
# are. Usage: help_paths.sh SURGYM SOURCE_DIR
set -euo pipefail
surgym=$1
cd "$2"
commands=$("$surgym" --help | awk '/^Subcommands:/ {on = 1; next} on && /^  [a-z]/ {print $1}')
[ -n "$commands" ] || { echo "no subcommands found in surgym --help"; exit 1; }
checked=0 missing=0
for c in $commands; do
  named=$("$surgym" "$c" --help |
    grep -oE '\b(benchmarks|models|tools|docs)/[A-Za-z0-9_./-]*[A-Za-z0-9_]|[A-Za-z0-9_./-]+\.toml\b' |
    sort -u || true)
  for p in $named; do
    checked=$((checked + 1))
    [ -e "$p" ] || { echo "surgym $c --help names $p, which does not exist"; missing=$((missing + 1)); }
  done
done
[ "$checked" -gt 0 ] || { echo "no repository paths found in any help text"; exit 1; }
echo "$checked paths named in help texts, $missing missing"
[ "$missing" -eq 0 ]
