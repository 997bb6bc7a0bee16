#!/bin/bash
# Regenerate the issue-10 result tables of docs/benchmark.md and docs/feasibility.md
# from the run folders kept in docs/results/issue10 (see benchmarks/results_tables.py).
# Sets whose folders are missing are left out. A set of several folders merges their
# runs (a controller in two: the later folder's rows win): the la_* folders are the
# fifth session's lookahead-only reruns after the follow stage (docs/baselines.md).
cd "$(dirname "$0")/.." || exit 1
R=docs/results/issue10
args=()
add_set() { # label dir...
  local label=$1; shift
  for d in "$@"; do [ -e "$R/$d/summary.json" ] || return 0; done
  local dirs=(); for d in "$@"; do dirs+=("$R/$d"); done
  args+=(--set "$label" "${dirs[@]}")
}
add_oracle() { [ -e "$R/$2/feasibility.json.gz" ] && args+=(--oracle "$1" "$R/$2"); }
add_events() { [ -e "$R/$2/events_summary.json" ] && args+=(--events "$1" "$R/$2/events_summary.json"); }
add_set "WAM seed 0, 4 s" bf_wam la_wam_s0_4s
add_set "WAM seed 0, 4 s, lookahead on the wall clock" wallclock_bench_wam_s0_lookahead
add_set "Panda seed 0, 4 s" bench_panda_s0_4s bench_panda_s0_4s_rest la_panda_s0_4s
add_set "WAM seed 1, 10 s" bench_wam_s1_10s la_wam_s1_10s
add_set "WAM seed 2, 10 s" bench_wam_s2_10s la_wam_s2_10s
add_set "Panda seed 1, 10 s" bench_panda_s1_10s
add_set "Panda seed 2, 10 s" bench_panda_s2_10s
add_events "WAM seed 0, 4 s (CPU-time budget)" la_wam_s0_4s
add_events "WAM seed 0, 4 s (wall-clock budget)" wallclock_bench_wam_s0_lookahead
add_events "Panda seed 0, 4 s (CPU-time budget)" la_panda_s0_4s
add_events "WAM seed 1, 10 s (CPU-time budget)" la_wam_s1_10s
add_events "WAM seed 2, 10 s (CPU-time budget)" la_wam_s2_10s
add_events "Panda seed 1, 10 s (CPU-time budget)" bench_panda_s1_10s
add_events "Panda seed 2, 10 s (CPU-time budget)" bench_panda_s2_10s
add_oracle "WAM seed 0, 4 s" feas_wam_s0_4s
add_oracle "Panda seed 0, 4 s" feas_panda_s0_4s
add_oracle "WAM seed 1, 10 s" feas_wam_s1_10s
add_oracle "WAM seed 2, 10 s" feas_wam_s2_10s
add_oracle "Panda seed 1, 10 s" feas_panda_s1_10s
add_oracle "Panda seed 2, 10 s" feas_panda_s2_10s
exec python benchmarks/results_tables.py "${args[@]}" --times $R/walltimes.txt \
    --write docs/benchmark.md docs/feasibility.md
