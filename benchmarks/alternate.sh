# Sourced by the before/after scripts (compare_commits.sh, suite_same_tests.sh).
#
# alternate ROUNDS OLD_SHA NEW_SHA: the caller's run(label, sha, round) for old, new, new, old,
# old, new, ...: a drift of the host's speed within the window hits both commits alike.
alternate() {
    local rounds=$1 old_sha=$2 new_sha=$3 r
    for ((r = 1; r <= rounds; r++)); do
        if ((r % 2)); then
            run old "$old_sha" "$r"; run new "$new_sha" "$r"
        else
            run new "$new_sha" "$r"; run old "$old_sha" "$r"
        fi
    done
}
