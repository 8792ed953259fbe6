#!/usr/bin/env bash
# Run one command from two commits' trees, alternated, ROUNDS times each, in one window.
#
# Why: on a shared host the speed drifts by tens of per cent within minutes, so a before and an
# after figure mean something only when measured side by side; this alternates them (old, new,
# new, old, old, new, ...) so that a drift hits both alike, and keeps every run's output.
#
#   benchmarks/compare_commits.sh OLD NEW ROUNDS OUTDIR -- COMMAND [ARGS...]
#
# COMMAND runs in each commit's worktree (made under $TMPDIR, removed at the end) with that tree
# on PYTHONPATH and this checkout's .venv first on PATH; "{out}" in its arguments becomes
# OUTDIR/<label>_<commit>_<round> (e.g. --json {out}.json), and its stdout and stderr go to
# that name with .log. Example, the bench's hallway row before and after:
#
#   benchmarks/compare_commits.sh a057227 HEAD 2 benchmarks/results/x -- \
#       python -m training.cli bench --games hallway --batch 16 --no-compile-time --json {out}.json
set -euo pipefail

if [[ $# -lt 6 || $5 != "--" ]]; then
    sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
fi
old=$1 new=$2 rounds=$3 outdir=$4
shift 5
repo=$(git rev-parse --show-toplevel)
venv_bin="$repo/.venv/bin"
mkdir -p "$outdir"
outdir=$(cd "$outdir" && pwd)
work=$(mktemp -d)
trap 'git -C "$repo" worktree remove --force "$work/old" >/dev/null 2>&1 || true;
      git -C "$repo" worktree remove --force "$work/new" >/dev/null 2>&1 || true;
      rm -rf "$work"' EXIT
old_sha=$(git -C "$repo" rev-parse --short "$old")
new_sha=$(git -C "$repo" rev-parse --short "$new")
git -C "$repo" worktree add --detach -q "$work/old" "$old_sha"
git -C "$repo" worktree add --detach -q "$work/new" "$new_sha"

run() {  # label sha round
    local label=$1 sha=$2 round=$3 tree="$work/$1"
    local out="$outdir/${label}_${sha}_${round}"
    local args=()
    for a in "${command[@]}"; do args+=("${a//\{out\}/$out}"); done
    echo "$(date -u +%H:%M:%S) $label $sha round $round: ${args[*]}"
    (cd "$tree" && PATH="$venv_bin:$PATH" PYTHONPATH="$tree" "${args[@]}") >"$out.log" 2>&1 \
        || { echo "  failed (rc $?), see $out.log"; return 1; }
    tail -n 3 "$out.log" | sed 's/^/  /'
}

command=("$@")
# shellcheck source=alternate.sh
source "$(dirname "$0")/alternate.sh"
alternate "$rounds" "$old_sha" "$new_sha"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
