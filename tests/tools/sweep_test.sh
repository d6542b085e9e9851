#!/usr/bin/env bash
# The sweep runner end to end: usage: sweep_test.sh SURGYM SMOKE_CONFIG WORK_DIR CASE
#   determinism  the smoke sweep run four ways gives the same results: in one process (2 jobs),
#                under `mpirun -np 2 --oversubscribe`, as two --shard directories merged with
#                sweep-merge, and killed with SIGKILL mid-way then rerun
#   failures     a run that fails is recorded with its error, the others finish, a rerun retries
#                it; another config's sweep directory is refused
#   regress      (SMOKE_CONFIG = the regression sweep, next to its goldens/) the fresh curves
#                equal the goldens; a golden changed by one number is caught, with where, and one
#                an update short
set -euo pipefail
surgym=$1 config=$2 work=$3 case=$4
rm -rf "$work"
mkdir -p "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
count() { ls "$@" 2>/dev/null | wc -l || true; }  # files matching, 0 if none

# Everything a run's results are: the report's tables, each run's progress log without the
# wall-clock columns (the last three), evaluation metrics and final checkpoint.
fingerprint() {
  local dir=$1
  cat "$dir/report/summary.csv"
  for run in "$dir"/runs/*/; do
    echo "== $(basename "$run")"
    cut -d, -f1-$(($(head -1 "$run/train/progress.csv" | tr , '\n' | wc -l) - 3)) "$run/train/progress.csv"
    sha256sum < "$run/train/final.ckpt"
    for e in "$run"/eval_*.json; do grep -v '"policy"' "$e"; done
  done
}

case $case in
determinism)
  "$surgym" sweep "$config" --out "$work/single" --jobs 2 2>&1 | tee "$work/single.log"
  [ -f "$work/single/report/report.md" ] || fail "no report"
  # Once a run has ended, its training and evaluation times give the ETA of the rest.
  grep -Eq "^sweep smoke: 1 done, .* \| ETA [0-9][0-9hms]*$" "$work/single.log" ||
    fail "no ETA after the first finished run"
  [ "$(count "$work"/single/runs/*/eval_progress.json)" = 0 ] || fail "eval_progress.json left"
  [ -f "$work/single/report/learning_curves.png" ] || fail "no learning curves"
  [ -f "$work/single/report/cost_curves.png" ] || fail "no cost curves"
  [ "$(ls "$work/single/runs" | wc -l)" = 8 ] || fail "expected 8 runs"
  grep -q "| S0 | lppo | - | return | 2 |" "$work/single/report/report.md" || fail "no lppo row"
  grep -q "^8 finished runs, 8 of the sweep file's 8 " "$work/single/report/report.md" ||
    fail "the report does not count the sweep file's runs"

  # A rerun of a finished sweep runs nothing.
  "$surgym" sweep "$config" --out "$work/single" --jobs 2 2>&1 | tee "$work/rerun.log"
  grep -q "8 done before, 0 to run" "$work/rerun.log" || fail "rerun did not skip finished runs"

  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  mpirun -np 2 --oversubscribe "$surgym" sweep "$config" --out "$work/mpi" --jobs 1 \
    2>&1 | tee "$work/mpi.log"
  grep -q "\[rank 1\] run" "$work/mpi.log" || fail "rank 1 ran nothing"
  grep -q "\[rank 0\] run" "$work/mpi.log" || fail "rank 0 ran nothing"

  # Two shards into two directories (e.g. two Slurm array tasks), merged and reported.
  "$surgym" sweep "$config" --out "$work/shard0" --shard 0/2 --jobs 2
  "$surgym" sweep "$config" --out "$work/shard1" --shard 1/2 --jobs 2
  [ "$(count "$work"/shard0/runs/*/result.json)" = 4 ] || fail "shard 0/2 is not half the sweep"
  "$surgym" sweep-merge --out "$work/merged" "$work/shard0" "$work/shard1"
  "$surgym" report "$work/merged"

  # Kill the sweep (SIGKILL: no chance to clean up) once some runs finished and others run.
  "$surgym" sweep "$config" --out "$work/killed" --jobs 2 > "$work/killed.log" 2>&1 &
  pid=$!
  # The moment: 3 runs done and another with a checkpoint but no result. A run may finish while
  # this looks, so the sweep and its runs are stopped (SIGSTOP) before the look that decides.
  interrupted_run() {
    for run in "$work"/killed/runs/*/; do
      [ -f "$run/train/latest.ckpt" ] && [ ! -f "$run/result.json" ] && echo "$run" && return
    done
    return 0
  }
  moment() {
    [ "$(count "$work"/killed/runs/*/result.json)" -ge 3 ] && [ -n "$(interrupted_run)" ]
  }
  for _ in $(seq 1 2400); do
    if moment; then
      kill -STOP $pid
      children=$(pgrep -f "sweep-run $work/killed" || true)
      [ -z "$children" ] || kill -STOP $children 2>/dev/null || true  # one may have just ended
      moment && break
      [ -z "$children" ] || kill -CONT $children 2>/dev/null || true
      kill -CONT $pid
    fi
    sleep 0.05
  done
  kill -9 $pid  # its runs die with it (PR_SET_PDEATHSIG), stopped or not
  wait $pid 2>/dev/null || true
  sleep 0.5
  if pgrep -f "sweep-run $work/killed"; then fail "runs outlived the killed sweep"; fi
  left=$(count "$work"/killed/runs/*/result.json)
  [ "$left" -lt 8 ] || fail "the sweep finished before it was killed"
  # One interrupted run as if another build had started it: its manifest keeps that build and
  # lists the one that finishes it, and the report says so.
  partial=$(interrupted_run)
  [ -n "$partial" ] || fail "no interrupted run with a checkpoint"
  sed -i 's/"git_commit": "[^"]*"/"git_commit": "an-earlier-build"/' "$partial/manifest.json"
  # A finished run's evaluation progress, as a kill between its process's end and the runner's
  # clean-up leaves it: the rerun removes it.
  finished=$(dirname "$(ls "$work"/killed/runs/*/result.json | head -1)")
  echo '{"train_seconds": 1, "eval_seconds": 1, "episodes_done": 2}' > "$finished/eval_progress.json"
  "$surgym" sweep "$config" --out "$work/killed" --jobs 2 2>&1 | tee "$work/resumed.log"
  grep -q "$left done before, $((8 - left)) to run" "$work/resumed.log" ||
    fail "the rerun did not run exactly the $((8 - left)) missing runs"
  grep -q '"git_commit": "an-earlier-build"' "$partial/manifest.json" ||
    fail "the manifest lost the build that started the run"
  grep -q '"resumed_by"' "$partial/manifest.json" || fail "the manifest lacks the resuming build"
  grep -q "1 run(s) resumed by another build" "$work/resumed.log" ||
    fail "the report does not say that a run was resumed by another build"
  [ "$(count "$work"/killed/runs/*/eval_progress.json)" = 0 ] ||
    fail "eval_progress.json left after the rerun"

  fingerprint "$work/single" > "$work/single.txt"
  fingerprint "$work/mpi" > "$work/mpi.txt"
  fingerprint "$work/killed" > "$work/killed.txt"
  fingerprint "$work/merged" > "$work/merged.txt"
  diff "$work/single.txt" "$work/merged.txt" || fail "merged shards differ from one process"
  diff "$work/single.txt" "$work/mpi.txt" || fail "mpirun results differ from one process"
  diff "$work/single.txt" "$work/killed.txt" || fail "killed-and-rerun results differ"
  cmp "$work/single/report/aggregate.csv" "$work/killed/report/aggregate.csv"
  echo "determinism: single = mpi = merged shards = killed+rerun ($left runs had finished at the kill)"
  ;;
failures)
  # A third env fine-tunes the S0 policies with another network size: its runs fail when they
  # load the checkpoint they start from (nothing checks that before the runs).
  cat "$config" - > "$work/broken.toml" <<'TOML'
[[envs]]
id = "ColonNavSafe-v0"
label = "S0-ft"
args = { colon = "S0", max_steps = 100 }
init_from = "S0"
train = { hidden = "32,32", total_steps = 256 }
TOML
  if "$surgym" sweep "$work/broken.toml" --out "$work/out" --jobs 2 > "$work/out.log" 2>&1; then
    fail "a sweep with failed runs exited 0"
  fi
  cat "$work/out.log"
  grep -q "error: 4 run(s) failed: S0-ft-" "$work/out.log" || fail "failures not reported"
  [ "$(count "$work"/out/runs/*/result.json)" = 8 ] || fail "the good runs did not finish"
  grep -q '"error": "surgym: error: .*checkpoint to start from has network' \
    "$work/out/runs/S0-ft-ppo-s1/failed.json" || fail "failed.json lacks the error"
  [ -f "$work/out/report/report.md" ] || fail "no report of the finished runs"
  "$surgym" sweep "$work/broken.toml" --out "$work/out" --jobs 2 > "$work/retry.log" 2>&1 || true
  grep -q "8 done before, 4 to run (0 resumed, 4 retried)" "$work/retry.log" ||
    fail "the rerun did not retry the failed runs"

  # Another config into the same directory: refused, nothing run.
  sed 's/seeds = "1..2"/seeds = "1..3"/' "$config" > "$work/other.toml"
  if "$surgym" sweep "$work/other.toml" --out "$work/out" > "$work/mix.log" 2>&1; then
    fail "mixing sweeps was not refused"
  fi
  grep -q "holds sweep 'smoke'.*--mix" "$work/mix.log" || fail "unclear mixing error"
  [ "$(wc -l < "$work/mix.log")" = 1 ] || fail "the mixing error is not one line"
  # With --mix, more seeds go into the same directory: the finished runs are kept.
  "$surgym" sweep "$work/other.toml" --out "$work/out" --mix --jobs 2 > "$work/more.log" 2>&1
  grep -q "8 done before, 4 to run" "$work/more.log" || fail "added seeds did not keep the done runs"

  # A finished run of another configuration under the same name is refused, not passed off as
  # this config's; nothing runs.
  sed 's/total_steps = 1024/total_steps = 2048/' "$config" > "$work/changed.toml"
  if "$surgym" sweep "$work/changed.toml" --out "$work/out" --mix > "$work/changed.log" 2>&1; then
    fail "a finished run of another configuration was taken as done"
  fi
  grep -q "S0-[a-z-]*s1/run.json holds another configuration of S0-[a-z-]*s1, finished" \
    "$work/changed.log" || fail "unclear error for a finished run of another configuration"
  [ "$(wc -l < "$work/changed.log")" = 1 ] || fail "that error is not one line"
  [ "$(count "$work"/out/runs/*/result.json)" = 12 ] || fail "the refused sweep ran something"

  # Merging a directory whose finished run has another configuration keeps the target's, and
  # says so.
  cp -r "$work/out" "$work/out2"
  sed -i 's/"seed": 1,/"seed": 7,/' "$work/out2/runs/S0-ppo-s1/run.json"
  "$surgym" sweep-merge --out "$work/out" "$work/out2" --mix > "$work/merge.log" 2>&1
  grep -q "warning: kept $work/out's S0-ppo-s1: $work/out2's has another configuration" \
    "$work/merge.log" || fail "a conflicting run in a merge was not reported"
  [ "$(grep -c warning "$work/merge.log")" = 1 ] || fail "identical runs reported as conflicting"
  grep -q '"seed": 1,' "$work/out/runs/S0-ppo-s1/run.json" || fail "the merge replaced a run"
  # The smoke sweep again (2 of the 3 seeds): nothing to run, and its report says how many of
  # the 12 runs it reports are the sweep file's.
  "$surgym" sweep "$config" --out "$work/out" --mix --jobs 2 > "$work/again.log" 2>&1
  grep -q "^12 finished runs, 8 of the sweep file's 8 " "$work/out/report/report.md" ||
    fail "the report does not tell the sweep file's runs from the others"
  # A damaged sweep.json (a run name that is not a string): one line naming it.
  sed -i 's/"S0-ppo-s1"/1/' "$work/out/sweep.json"
  if "$surgym" report "$work/out" > "$work/damaged.log" 2>&1; then fail "a damaged sweep.json was reported"; fi
  grep -q "sweep.json: 'runs' is not a list of run names" "$work/damaged.log" || fail "unclear sweep.json error"
  [ "$(wc -l < "$work/damaged.log")" = 1 ] || fail "the sweep.json error is not one line"
  echo "failures: recorded, others finished, retried; mixing refused; seeds added; conflicts refused"
  ;;
regress)
  goldens=$(dirname "$config")/goldens
  "$surgym" regress "$config" --goldens "$goldens" --out "$work/runs"
  # One changed number in a copy of the goldens: found, and named.
  cp -r "$goldens" "$work/goldens"
  for f in "$work"/goldens/*/S0-ppo-s1.csv; do
    awk -F, -v OFS=, 'NR == 5 { $4 = $4 + 0.5 } { print }' "$f" > "$f.new" && mv "$f.new" "$f"
  done
  if "$surgym" regress "$config" --goldens "$work/goldens" --out "$work/runs" > "$work/diff.log" 2>&1; then
    fail "a changed golden was not caught"
  fi
  cat "$work/diff.log"
  grep -q "S0-ppo-s1: DIFFERS.*curves part at row 4 (global_step 512): charts/episodic_return" \
    "$work/diff.log" || fail "the difference is not located"
  grep -q "S0-lppo-s1: same curve" "$work/diff.log" || fail "the unchanged golden was not matched"
  # A golden one update short (the run's curve goes on past its end) does not match either.
  rm -r "$work/goldens"
  cp -r "$goldens" "$work/goldens"
  for f in "$work"/goldens/*/S0-lppo-s1.csv; do
    rows=$(($(wc -l < "$f") - 1))
    head -n -1 "$f" > "$f.new" && mv "$f.new" "$f"
  done
  if "$surgym" regress "$config" --goldens "$work/goldens" --out "$work/runs" > "$work/short.log" 2>&1; then
    fail "a golden one update short was not caught"
  fi
  cat "$work/short.log"
  grep -q "S0-lppo-s1: DIFFERS.*the run logged $rows updates, the golden $((rows - 1))$" \
    "$work/short.log" || fail "the short golden is not named"
  echo "regress: goldens match; a changed golden is caught where it changed, a short one too"
  ;;
*)
  fail "unknown case $case"
  ;;
esac
