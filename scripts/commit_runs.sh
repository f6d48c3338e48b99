#!/usr/bin/env bash
# A tool of the sweeps (no document): the runs it commits feed whatever their profile feeds.
# Commit each finished run of the given profiles as it lands (a run directory holds DONE only when complete), with
# the removal of its committed checkpoint, if it had one.
# Usage: scripts/commit_runs.sh PROFILE [PROFILE ...]                (loops until killed; one commit per run)
#        scripts/commit_runs.sh --checkpoints PROFILE [PROFILE ...]  (once, after a sweep paused at --stop-after:
#        commits each paused run's checkpoint, which a later session's fresh checkout resumes from; decision 0049)
set -u
cd "$(dirname "$0")/.."
commit() {  # commit MESSAGE PATH...: retried, since a second committer may hold git's lock
  local message=$1; shift
  for try in 1 2 3 4 5; do
    git commit -q -m "$message" -- "$@" && return 0
    sleep 7
  done
  return 1
}
if [ "${1:-}" = "--checkpoints" ]; then
  shift
  for profile in "$@"; do
    for info in data/"$profile"/*/.seed_*.resume/checkpoint.json; do
      [ -e "$info" ] || continue
      resume=$(dirname "$info"); exp=$(basename "$(dirname "$resume")"); seed=$(basename "$resume" .resume)
      step=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['steps'])" "$info")
      git add -A -f -- "$resume" && commit "$profile profile: $exp ${seed#.} paused at step $step (its checkpoint, to resume from)" "$resume"
    done
  done
  exit 0
fi
while true; do
  for profile in "$@"; do
    for done in data/"$profile"/*/seed_*/DONE; do
      [ -e "$done" ] || continue
      dir=$(dirname "$done")
      if [ -n "$(git status --porcelain -- "$dir")" ]; then
        exp=$(basename "$(dirname "$dir")"); seed=$(basename "$dir")
        resume="$(dirname "$dir")/.$seed.resume"
        paths=("$dir")
        [ -n "$(git ls-files -- "$resume")" ] && paths+=("$resume")
        git add -A -- "${paths[@]}" && commit "$profile profile: $exp $seed" "${paths[@]}"
      fi
    done
  done
  sleep 60
done
