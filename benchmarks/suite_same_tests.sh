#!/usr/bin/env bash
# Time the test suite's tests that both commits have, from fresh clones, alternated.
#
# Why: a suite that gained tests takes longer for that alone; "the suite is no slower" means
# something for a change only when both commits run the same tests. This clones OLD and NEW
# (each with its own venv, `make setup`), lists each one's tests (pytest --collect-only), keeps
# the tests NEW still has (an old test that moved or was renamed is followed through RENAMES),
# and runs them the README's way (pytest -n auto --dist loadfile: both cores) from each clone,
# old, new, new, old, ..., each with an empty numba cache so that compiling the kernels counts.
#
#   benchmarks/suite_same_tests.sh OLD NEW ROUNDS OUTDIR [RENAMES]
#
# RENAMES: a file of tab-separated "old id prefix<TAB>new id prefix" lines (a moved file, a
# test split into parameters). OUTDIR gets ids_old.txt and ids_new.txt (the same tests, in each
# commit's names), every run's log, and times.txt: one line a run with pytest's own summary.
set -euo pipefail

if [[ $# -lt 4 ]]; then
    sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
fi
old=$1 new=$2 rounds=$3 outdir=$4 renames=${5:-/dev/null}
repo=$(git rev-parse --show-toplevel)
mkdir -p "$outdir"
outdir=$(cd "$outdir" && pwd)
renames=$(realpath "$renames")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
old_sha=$(git -C "$repo" rev-parse --short "$old")
new_sha=$(git -C "$repo" rev-parse --short "$new")

for label in old new; do
    sha=$old_sha
    [[ $label == new ]] && sha=$new_sha
    git clone -q "$repo" "$work/$label"
    git -C "$work/$label" checkout -q "$sha"
    (cd "$work/$label" && make setup >"$outdir/setup_${label}_$sha.log" 2>&1)
    (cd "$work/$label" && .venv/bin/python -m pytest --collect-only -q -p no:cacheprovider) \
        2>/dev/null | grep '::' | sort >"$work/all_$label.txt"
done

# each old id in the new commit's name (the longest matching prefix of RENAMES, else itself)
"$work/new/.venv/bin/python" - "$work/all_old.txt" "$work/all_new.txt" "$renames" \
    "$outdir/ids_old.txt" "$outdir/ids_new.txt" <<'EOF'
import sys

old_ids, new_ids, renames_file, old_out, new_out = sys.argv[1:]
renames = [line.rstrip("\n").split("\t") for line in open(renames_file) if line.strip()]
renames.sort(key=lambda pair: -len(pair[0]))
present = set(open(new_ids).read().splitlines())
kept_old, kept_new = [], []
for old_id in open(old_ids).read().splitlines():
    new_id = next((new + old_id[len(prefix):] for prefix, new in renames
                   if old_id.startswith(prefix)), old_id)
    if new_id in present:
        kept_old.append(old_id)
        kept_new.append(new_id)
open(old_out, "w").write("".join(f"{i}\n" for i in kept_old))
open(new_out, "w").write("".join(f"{i}\n" for i in sorted(set(kept_new))))
print(f"{len(kept_old)} of the old commit's tests are in the new one ({len(present)} tests)")
EOF

run() {  # label sha round
    local label=$1 sha=$2 round=$3
    local log="$outdir/suite_${label}_${sha}_${round}.log"
    rm -rf "$work/numba" && mkdir "$work/numba"
    echo "$(date -u +%H:%M:%S) $label $sha round $round"
    local start rc=0
    start=$(date +%s)
    (cd "$work/$label" && NUMBA_CACHE_DIR="$work/numba" .venv/bin/python -m pytest -q -n auto \
        --dist loadfile --durations=15 -p no:cacheprovider "@$outdir/ids_$label.txt") \
        >"$log" 2>&1 || rc=$?
    echo "$label $sha round $round rc=$rc wall=$(($(date +%s) - start))s: $(tail -n 1 "$log")" \
        | tee -a "$outdir/times.txt"
}

# shellcheck source=alternate.sh
source "$(dirname "$0")/alternate.sh"
alternate "$rounds" "$old_sha" "$new_sha"
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$outdir/times.txt"
