#!/usr/bin/env bash
# Ctrl-C during `surgym video` must stop it cleanly: exit 130, one line on stderr, and an MP4
# that still decodes, with the frames written so far.
set -euo pipefail
surgym=$1 count=$2 out=$3/interrupted.mp4
rm -f "$out"
"$surgym" video Fixture-v0 --policy random --episodes 1000 --max-frames 1000000 --size 256 \
  --out "$out" 2>"$3/interrupt.err" &
pid=$!
# Interrupt once frames are being written (the command reports every 100): a fixed sleep could
# land before the first frame on a slow or sanitized build.
for _ in $(seq 600); do
  grep -q "^surgym video: [0-9]* frames" "$3/interrupt.err" && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.2
done
kill -INT $pid 2>/dev/null || true  # an early exit is reported below with its code
rc=0
wait $pid || rc=$?
[ "$rc" -eq 130 ] || { echo "exit code $rc, expected 130"; cat "$3/interrupt.err"; exit 1; }
[ "$(tail -n 1 "$3/interrupt.err" | grep -c "^surgym: interrupted: .* holds the [0-9]* frames")" -eq 1 ] || { echo "last stderr line is not the interruption"; cat "$3/interrupt.err"; exit 1; }
frames=$("$count" "$out")
[ "$frames" -gt 0 ] || { echo "no frames decoded"; exit 1; }
echo "interrupted cleanly after $frames frames"
