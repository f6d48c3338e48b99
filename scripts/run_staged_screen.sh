#!/usr/bin/env bash
# Feeds docs/decisions.md ("Staged screening") through the ad_screen runs it makes.
# Drive the staged agent-decision screen (docs/decisions.md): run the chooser's next command, re-read the
# results, repeat until the screen is finished. Each step is a resumable sweep, so killing this loses at most
# the runs in flight. Usage: scripts/run_staged_screen.sh [WORKERS]   (default 2)
set -eu
cd "$(dirname "$0")/.."
workers="${1:-2}"
python=".venv/bin/python"
[ -x "$python" ] || python=python
previous=""
while true; do
  command=$("$python" scripts/choose_ad_variants.py --next)
  if [ -z "$command" ]; then
    echo "the staged screen is finished: python scripts/choose_ad_variants.py --write"
    break
  fi
  if [ "$command" = "$previous" ]; then
    echo "the same runs again after a finished sweep; stopping (see the sweep's log)" >&2
    exit 1
  fi
  previous="$command"
  echo "[$(date -u +%H:%M:%S)] $command --workers $workers"
  # shellcheck disable=SC2086  # the command is the chooser's, split into words on purpose
  $python -m ${command#python -m } --workers "$workers"
done
