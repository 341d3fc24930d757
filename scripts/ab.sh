#!/usr/bin/env bash
# Compare the substep time of two builds in one run, alternating them (docs/performance.md,
# "Comparing two builds").
#
#   bash scripts/ab.sh [-r ROUNDS] [-m thesis|production] [-s SAMPLES] [-w WINDOWS] REV_A [REV_B]
#
# REV_A and REV_B are git revisions; REV_B defaults to the working tree (uncommitted changes
# included). Each is built in release mode from a copy under target/ab/ with the program of
# benches/substep_timing.rs as it is in the working tree (so both builds time the same case),
# then the two binaries run in turn ROUNDS times (default 5). Each run takes SAMPLES short
# samples (default 2000) of the settled idle case and prints their minimum, 10th percentile
# and median per substep, and the core's clock under load. The summary gives, per build, the
# median over the rounds of each figure and the ratios B/A, and whether both builds end in the
# same state bits (a change meant to be bit for bit must say "same"). With -w WINDOWS the
# samples take that many successive windows of the settled case in turn (substep_timing's
# --windows) instead of one window again and again, which the branch predictors learn: use it
# for a change to data-dependent branches, and for production figures nearer the case's
# average (one window's median is about 6 % below that of 250 windows, session 27); the
# samples then differ in their work, so compare the medians, not the minima.
#
# On a shared machine compare the minima and the 10th percentiles: bursts of load from
# elsewhere move the medians by tens of percent within minutes, the low figures by a few. And
# code placement alone has moved the thesis step by about 6 % (session 24: leaving work out
# measured slower), so a smaller difference says little either way.
set -euo pipefail

rounds=5
mode=thesis
samples=2000
windows=1
while getopts "r:m:s:w:h" opt; do
    case $opt in
        r) rounds=$OPTARG ;;
        m) mode=$OPTARG ;;
        s) samples=$OPTARG ;;
        w) windows=$OPTARG ;;
        h | *)
            sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'
            exit 2
            ;;
    esac
done
shift $((OPTIND - 1))
if [[ $# -lt 1 || $# -gt 2 ]]; then
    echo "ab.sh: give one or two revisions (see -h)" >&2
    exit 2
fi
case $mode in thesis | production) ;; *)
    echo "ab.sh: -m must be thesis or production, not '$mode'" >&2
    exit 2
    ;;
esac
[[ $rounds =~ ^[1-9][0-9]*$ ]] || { echo "ab.sh: -r must be a whole number above 0, not '$rounds'" >&2; exit 2; }
[[ $samples =~ ^[1-9][0-9]*$ ]] || { echo "ab.sh: -s must be a whole number above 0, not '$samples'" >&2; exit 2; }
[[ $windows =~ ^[1-9][0-9]*$ ]] || { echo "ab.sh: -w must be a whole number above 0, not '$windows'" >&2; exit 2; }

root=$(git -C "$(dirname "$0")/.." rev-parse --show-toplevel)
cd "$root"
ab=$root/target/ab
mkdir -p "$ab/bin"
timing=$root/benches/substep_timing.rs

# Copy revision $1 (or the working tree for WORKTREE) to $ab/src-$2 and build it as $ab/bin/$2.
build() {
    local rev=$1 label=$2 src=$ab/src-$2
    rm -rf "$src"
    mkdir -p "$src"
    if [[ $rev == WORKTREE ]]; then
        # Tracked and untracked files as they are now (one deleted but still tracked: left out).
        git ls-files -z --cached --others --exclude-standard \
            | while IFS= read -r -d '' f; do if [[ -e $f ]]; then printf '%s\0' "$f"; fi; done \
            | tar --null -T - -cf - | tar -xf - -C "$src"
    else
        git rev-parse --verify --quiet "$rev^{commit}" > /dev/null \
            || { echo "ab.sh: '$rev' is not a revision of this repository" >&2; exit 2; }
        git archive "$rev" | tar -xf - -C "$src"
    fi
    # New times on every file: cargo decides what to rebuild by them, and the copy keeps the
    # revision's (older than the last build made in this directory).
    find "$src" -type f -exec touch {} +
    mkdir -p "$src/examples"
    cp "$timing" "$src/examples/ab_substep_timing.rs"
    echo "building $label ($rev) ..." >&2
    CARGO_TARGET_DIR=$ab/target cargo build --quiet --release --example ab_substep_timing \
        --manifest-path "$src/Cargo.toml"
    cp "$ab/target/release/examples/ab_substep_timing" "$ab/bin/$label"
}

rev_a=$1
rev_b=${2:-WORKTREE}
build "$rev_a" A
build "$rev_b" B

log=$ab/last-run.txt
: > "$log"
echo "A = $rev_a, B = $rev_b; $mode mode, $rounds rounds of $samples samples over $windows window(s), alternating" >&2
for ((r = 1; r <= rounds; r++)); do
    for label in A B; do
        line=$("$ab/bin/$label" "$mode" --samples "$samples" --windows "$windows")
        echo "round $r $label $line" | tee -a "$log"
    done
done

awk '
function median(list, n,    i, j, t, a) {
    n = split(list, a, " ")
    for (i = 2; i <= n; i++) { t = a[i]; for (j = i - 1; j >= 1 && a[j] > t; j--) a[j + 1] = a[j]; a[j + 1] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
}
{
    b = $3
    for (i = 4; i <= NF; i++) {
        split($i, kv, "=")
        if (kv[1] == "min") mins[b] = mins[b] " " kv[2]
        if (kv[1] == "p10") p10s[b] = p10s[b] " " kv[2]
        if (kv[1] == "median") meds[b] = meds[b] " " kv[2]
        if (kv[1] == "state") state[b] = kv[2]
        if (kv[1] == "clock") clocks[b] = clocks[b] " " kv[2]
    }
}
END {
    printf "\n%-4s %10s %10s %10s %8s   ns per substep, medians over the rounds; clock in GHz\n", "", "min", "p10", "median", "clock"
    for (b = 0; b < 2; b++) {
        label = b ? "B" : "A"
        m[label] = median(mins[label]); p[label] = median(p10s[label]); d[label] = median(meds[label])
        printf "%-4s %10.1f %10.1f %10.1f %8.2f\n", label, m[label], p[label], d[label], median(clocks[label])
    }
    printf "B/A  %10.3f %10.3f %10.3f\n", m["B"] / m["A"], p["B"] / p["A"], d["B"] / d["A"]
    printf "state bits: %s\n", state["A"] == state["B"] ? "same" : "DIFFERENT (A " state["A"] ", B " state["B"] ")"
}' "$log"
