#!/usr/bin/env bash
# A tool of the sweeps (no document): the runs it commits feed whatever their profile feeds.
# Commit each finished run of the given profiles as it lands (a run directory holds DONE only when complete).
# Usage: scripts/commit_runs.sh PROFILE [PROFILE ...]   (loops until killed; one commit per run)
set -u
cd "$(dirname "$0")/.."
while true; do
  for profile in "$@"; do
    for done in data/"$profile"/*/seed_*/DONE; do
      [ -e "$done" ] || continue
      dir=$(dirname "$done")
      if [ -n "$(git status --porcelain -- "$dir")" ]; then
        exp=$(basename "$(dirname "$dir")"); seed=$(basename "$dir")
        for try in 1 2 3 4 5; do
          git add -- "$dir" && git commit -q -m "$profile profile: $exp $seed" -- "$dir" && break
          sleep 7
        done
      fi
    done
  done
  sleep 60
done
