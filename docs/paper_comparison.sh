#!/bin/sh
# What was tried to reproduce the paper's optimum (d = 0.366 m, v = 0.6323 m/s at T_s = 0.58 s)
# and top speed (0.73 m/s): the free optimum under other joint-velocity, torque and reach
# limits, with either constraint set; restarts from longer steps; T_s free; and the speed edge
# under the same limits. Prints the README's tables (a few minutes on two cores).
#
# Usage: docs/paper_comparison.sh [path/to/gaitlab]   (default: target/release/gaitlab)
set -eu
G=${1:-target/release/gaitlab}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT

"$G" model -q --write "$W/r6_2.toml" >/dev/null
robot() { # dq_max tau_max -> robot file
    f="$W/r$1_$2.toml"
    sed -e "s/^dq_max = 6.0/dq_max = $1/" -e "s/^tau_max = 2.0/tau_max = $2/" "$W/r6_2.toml" >"$f"
    echo "$f"
}
field() { sed -n "s/^  \"$2\": \([-0-9.e]*\),*$/\1/p" "$1/gait.json" | head -1; }
row() { # label dir exit
    printf '| %s | %.3f | %.3f | %.3f | %.3f | %s |\n' "$1" "$(field "$2" step_length)" \
        "$(field "$2" speed)" "$(field "$2" ts)" "$(field "$2" criterion)" "$3"
}
opt() { # label dir args...
    label=$1
    dir=$2
    shift 2
    code=0
    "$G" optimize -q -o "$dir" "$@" >/dev/null || code=$?
    row "$label" "$dir" "$code"
}

echo "| free optimum | d (m) | v (m/s) | T_s (s) | J | exit |"
echo "|---|---|---|---|---|---|"
for set in full paper; do
    opt "$set, SPEJBL limits (q̇max 6 rad/s, Γmax 2 N·m, reach 0.98)" "$W/$set" --constraints $set
    opt "$set, q̇max 12 rad/s" "$W/${set}_v" --constraints $set --robot "$(robot 12.0 2.0)"
    opt "$set, Γmax 3 N·m" "$W/${set}_t" --constraints $set --robot "$(robot 6.0 3.0)"
    opt "$set, q̇max 12, Γmax 3" "$W/${set}_vt" --constraints $set --robot "$(robot 12.0 3.0)"
    opt "$set, reach 1.0" "$W/${set}_r" --constraints $set --hip-reach 1.0
    opt "$set, T_s free in [0.3, 1.0] s" "$W/${set}_ts" --constraints $set --ts free
done
# Restarts from longer steps (q̇max 12, Γmax 3, where they are feasible): a gait at the speed
# of that step, then the free optimum from it.
R=$(robot 12.0 3.0)
for d in 0.29 0.32 0.35 0.366; do
    v=$(echo "$d / 0.58" | bc -l)
    "$G" optimize -q --robot "$R" --speed "$v" -o "$W/start_$d" >/dev/null || true
    opt "restart from d = $d m (q̇max 12, Γmax 3)" "$W/restart_$d" --robot "$R" --from "$W/start_$d"
done
echo
echo "| speed edge (T_s = 0.58 s unless free) | edge (m/s) | binding |"
echo "|---|---|---|"
edge() { # label args...
    label=$1
    shift
    out=$("$G" sweep -q --speeds 0.45 -o "$W/sweep" "$@" 2>/dev/null || true)
    v=$(echo "$out" | sed -n 's/^speed edge \([0-9.]*\) m\/s.*/\1/p')
    # A max-speed solve that stopped short of certifying the edge reports the feasible speed it
    # reached: a lower bound of the edge.
    [ -n "$v" ] || v=$(echo "$out" | sed -n 's/.*at a feasible gait of \([0-9.]*\) m\/s.*/≥ \1 (not certified)/p')
    b=$(echo "$out" | sed -n 's/.*; binding: \(.*\)$/\1/p' | sed 's/ (.*//')
    echo "| $label | ${v:-none} | ${b:-—} |"
}
edge "SPEJBL limits"
edge "q̇max 8 rad/s" --robot "$(robot 8.0 2.0)"
edge "q̇max 12 rad/s" --robot "$(robot 12.0 2.0)"
edge "Γmax 3 N·m" --robot "$(robot 6.0 3.0)"
edge "q̇max 12, Γmax 3" --robot "$(robot 12.0 3.0)"
edge "paper set" --constraints paper
edge "T_s free in [0.3, 1.0] s" --ts free
