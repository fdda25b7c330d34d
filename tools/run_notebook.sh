#!/usr/bin/env bash
# Runs one pipeline notebook: tools/run_notebook.sh SOURCE EXECUTED [papermill -p NAME VALUE ...]
# papermill executes SOURCE into EXECUTED in the project's kernel; nbstripout then removes
# what changes from run to run though the results do not (papermill's and Jupyter's
# timestamps and durations, the kernel's random cell ids), keeping every output, so the
# executed notebook is byte-identical whenever its results are.
# Kernels launched at the same moment (two DVC lanes, or experiments in parallel) can race
# for the same TCP ports, and then one never answers ("Kernel didn't respond in 60
# seconds", before any cell ran): that start, and only that, is tried again, at most 3 times.
set -euo pipefail
source_nb=$1
executed_nb=$2
shift 2
mkdir -p "$(dirname "$executed_nb")"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
for attempt in 1 2 3; do
  status=0  # papermill's stderr shown as it comes and kept in $log (pipefail: the status is papermill's)
  { papermill --kernel dpmpbkit --log-level WARNING --cwd . "$source_nb" "$executed_nb" "$@" 2>&1 1>&3 3>&- \
      | tee "$log" >&2; } 3>&1 || status=$?
  [[ $status -eq 0 ]] && break
  if [[ $attempt -lt 3 ]] && grep -q -e "Kernel didn't respond in" -e "Kernel died before replying to kernel_info" "$log"; then
    echo "run_notebook.sh: the kernel did not start (attempt $attempt of 3); starting it again" >&2
    continue
  fi
  exit "$status"
done
nbstripout --keep-output --keep-count --extra-keys "metadata.papermill.start_time metadata.papermill.end_time \
metadata.papermill.duration metadata.papermill.environment_variables cell.metadata.papermill cell.metadata.execution" \
  "$executed_nb"
