#!/usr/bin/env bash
# `dvc repro` of the whole study on both cores: tools/repro.sh [JOBS]
# Every stage runs on one core (E9 alone uses two workers). E10's rate models
# (rate_model@*: each collects its own data, no upstream stage) run in a second dvc
# process beside every stage not downstream of them; a last `dvc repro` then runs what
# is left (control_rate, summary) and checks that nothing is out of date. DVC releases
# its repo lock while a stage's command runs (dvc repro's parallel stage execution);
# --wait-for-lock makes each process wait while the other writes dvc.lock. The two
# lanes share no output, so the results are those of a plain `dvc repro`.
# JOBS=1 (or no rate model, or nothing else, to run) is a plain `dvc repro`.
set -euo pipefail
jobs=${1:-2}
if [[ $jobs -lt 2 ]]; then
  exec dvc repro
fi

# lane 2: the rate_model@* stages; lane 1: every stage that does not depend on one of them
mapfile -t side < <(dvc stage list --name-only | grep '^rate_model@' || true)
mapfile -t main < <(dvc dag --dot | python3 -c '
import re, sys
dot = sys.stdin.read()
edges = re.findall(r"\"([^\"]+)\" -> \"([^\"]+)\"", dot)
nodes = set(re.findall(r"^\"([^\"]+)\";$", dot, re.M)) | {n for e in edges for n in e}
later = set(sys.argv[1:])  # the rate models, then everything downstream of them
grown = True
while grown:
    new = {b for a, b in edges if a in later} - later
    later |= new
    grown = bool(new)
print("\n".join(sorted(nodes - later)))
' "${side[@]}")
if [[ ${#side[@]} -eq 0 || ${#main[@]} -eq 0 ]]; then  # nothing to run beside the rate models
  exec dvc repro
fi

log=.dvc/tmp/repro_rate_models.log
mkdir -p .dvc/tmp
echo "dvc repro in two lanes: ${side[*]} in the background (log: $log), beside: ${main[*]}"
dvc --wait-for-lock repro "${side[@]}" >"$log" 2>&1 &
side_pid=$!
trap 'kill $side_pid 2>/dev/null || true' INT TERM
main_status=0
dvc --wait-for-lock repro "${main[@]}" || main_status=$?
side_status=0
wait $side_pid || side_status=$?
trap - INT TERM
echo "--- rate models (lane 2) ---"
cat "$log"
if [[ $main_status -ne 0 || $side_status -ne 0 ]]; then
  echo "dvc repro failed: lane 1 exit $main_status, lane 2 (rate models) exit $side_status" >&2
  exit 1
fi
dvc repro
