#!/usr/bin/env bash
# Runs one pipeline notebook: tools/run_notebook.sh SOURCE EXECUTED [papermill -p NAME VALUE ...]
# papermill executes SOURCE into EXECUTED in the project's kernel; nbstripout then removes
# what changes from run to run though the results do not (papermill's and Jupyter's
# timestamps and durations, the kernel's random cell ids), keeping every output, so the
# executed notebook is byte-identical whenever its results are.
set -euo pipefail
source_nb=$1
executed_nb=$2
shift 2
mkdir -p "$(dirname "$executed_nb")"
papermill --kernel dpmpbkit --log-level WARNING --cwd . "$source_nb" "$executed_nb" "$@"
nbstripout --keep-output --keep-count --extra-keys "metadata.papermill.start_time metadata.papermill.end_time \
metadata.papermill.duration metadata.papermill.environment_variables cell.metadata.papermill cell.metadata.execution" \
  "$executed_nb"
