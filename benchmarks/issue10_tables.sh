#!/bin/bash
# Regenerate the issue-10 result tables of docs/benchmark.md and docs/feasibility.md
# from the run folders kept in docs/results (see benchmarks/results_tables.py).
# Sets whose folders are missing are left out. A set of several folders merges their
# runs (a controller in two: the later folder's rows win): the la_* folders are the
# fifth session's lookahead-only reruns after the follow stage (docs/baselines.md).
cd "$(dirname "$0")/.." || exit 1
R=docs/results
args=()
add_set() { # label dir...
  local label=$1; shift
  for d in "$@"; do [ -e "$R/$d/summary.json" ] || return 0; done
  local dirs=(); for d in "$@"; do dirs+=("$R/$d"); done
  args+=(--set "$label" "${dirs[@]}")
}
add_oracle() { [ -e "$R/$2/feasibility.json.gz" ] && args+=(--oracle "$1" "$R/$2"); }
add_events() { [ -e "$R/$2/events_summary.json" ] && args+=(--events "$1" "$R/$2/events_summary.json"); }
add_set "WAM seed 0, 4 s" wam_seed0_4s_mixed_benchmark_baselines wam_seed0_4s_mixed_benchmark_lookahead
add_set "WAM seed 0, 4 s, lookahead on the wall clock" wam_seed0_4s_mixed_benchmark_lookahead_wallclock
add_set "Panda seed 0, 4 s" panda_seed0_4s_mixed_benchmark panda_seed0_4s_mixed_benchmark_sns_safe panda_seed0_4s_mixed_benchmark_lookahead
add_set "WAM seed 1, 10 s" wam_seed1_10s_mixed_benchmark wam_seed1_10s_mixed_benchmark_lookahead
add_set "WAM seed 2, 10 s" wam_seed2_10s_mixed_benchmark wam_seed2_10s_mixed_benchmark_lookahead
add_set "Panda seed 1, 10 s" panda_seed1_10s_mixed_benchmark
add_set "Panda seed 2, 10 s" panda_seed2_10s_mixed_benchmark
add_events "WAM seed 0, 4 s (CPU-time budget)" wam_seed0_4s_mixed_benchmark_lookahead
add_events "WAM seed 0, 4 s (wall-clock budget)" wam_seed0_4s_mixed_benchmark_lookahead_wallclock
add_events "Panda seed 0, 4 s (CPU-time budget)" panda_seed0_4s_mixed_benchmark_lookahead
add_events "WAM seed 1, 10 s (CPU-time budget)" wam_seed1_10s_mixed_benchmark_lookahead
add_events "WAM seed 2, 10 s (CPU-time budget)" wam_seed2_10s_mixed_benchmark_lookahead
add_events "Panda seed 1, 10 s (CPU-time budget)" panda_seed1_10s_mixed_benchmark
add_events "Panda seed 2, 10 s (CPU-time budget)" panda_seed2_10s_mixed_benchmark
add_oracle "WAM seed 0, 4 s" wam_seed0_4s_mixed_feasibility
add_oracle "Panda seed 0, 4 s" panda_seed0_4s_mixed_feasibility
add_oracle "WAM seed 1, 10 s" wam_seed1_10s_mixed_feasibility
add_oracle "WAM seed 2, 10 s" wam_seed2_10s_mixed_feasibility
add_oracle "Panda seed 1, 10 s" panda_seed1_10s_mixed_feasibility
add_oracle "Panda seed 2, 10 s" panda_seed2_10s_mixed_feasibility
times=$(mktemp); for a in "${args[@]}"; do [ -f "$a/walltime.txt" ] && cat "$a/walltime.txt"; done > "$times"
exec "${PYTHON:-python}" benchmarks/results_tables.py "${args[@]}" --times "$times" \
    --write docs/benchmark.md docs/feasibility.md
