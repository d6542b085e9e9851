#!/usr/bin/env bash
# A crash in the middle of training prints what happened, that the run is kept and how to
# continue it, then dies of the same signal; `--resume` then finishes the run.
set -euo pipefail
surgym=$1 run=$2/crashed_run
rm -rf "$run"
args=(train --env Fixture-v0 --algo ppo --seed 1 --total-steps 100000 --num-envs 2
      --checkpoint-every 1 --out "$run" --resume)
"$surgym" "${args[@]}" 2>"$2/crash.err" &
pid=$!
for _ in $(seq 100); do [ -f "$run/latest.ckpt" ] && break; sleep 0.1; done
kill -SEGV $pid
rc=0
wait $pid || rc=$?
[ "$rc" -eq 139 ] || { echo "exit code $rc, expected 139 (128 + SIGSEGV)"; cat "$2/crash.err"; exit 1; }
grep -q "^surgym: fatal: SEGV (a crash, not bad input).*--resume" "$2/crash.err" ||
  { echo "no crash line on stderr"; cat "$2/crash.err"; exit 1; }
[ -f "$run/latest.ckpt" ] || { echo "the run's checkpoint is gone"; exit 1; }
"$surgym" "${args[@]}" 2>"$2/resume.err" ||
  { echo "resume failed"; cat "$2/resume.err"; exit 1; }
echo "crash reported; the run resumed"
