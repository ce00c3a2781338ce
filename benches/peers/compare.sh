#!/usr/bin/env bash
# The tool against the JAX peer on the quarter-car workload of `hydrogas bench`: the study
# `bench_plan` writes for N runs of S steps, run by `hydrogas run` on the CPU engine in f32 and
# f64 (wall-clock: start-up, planning, integration and writing the Arrow file) and by
# quarter_car_jax.py in f32 and f64 (its run time: compile excluded, block_until_ready), which
# also checks its metrics against the tool's file of the same precision. Prints the four times
# and the ratios tool/peer (above 1: the peer is faster).
#
#   benches/peers/compare.sh [--runs N] [--steps S] [--tool PATH] [-- PEER OPTIONS...]
#
# Defaults: 4098 runs x 6000 steps, the tool at target/release/hydrogas. The tool's binary is
# copied first, so that a rebuild during the comparison does not change what is timed.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
runs=4098
steps=6000
tool="$root/target/release/hydrogas"
peer_args=()
while [[ $# -gt 0 ]]; do
    case $1 in
        --runs) runs=$2; shift 2 ;;
        --steps) steps=$2; shift 2 ;;
        --tool) tool=$2; shift 2 ;;
        --) shift; peer_args=("$@"); break ;;
        -h|--help) sed -n '2,12p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "compare.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
if [[ ! -x $tool ]]; then
    echo "compare.sh: no tool binary at '$tool' (cargo build --release, or --tool)" >&2
    exit 2
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$tool" "$work/hydrogas"
python3 "$here/quarter_car_jax.py" --runs "$runs" --steps "$steps" --write-study "$work/study.toml"

now() { date +%s.%N; }
for p in f32 f64; do
    start=$(now)
    "$work/hydrogas" run "$work/study.toml" -o "$work/tool_$p.arrow" --backend cpu \
        --precision "$p" 2> "$work/tool_$p.log"
    awk -v a="$start" -v b="$(now)" 'BEGIN { printf "%.6f\n", b - a }' > "$work/tool_$p.s"
    echo "tool $p: $(tail -n 1 "$work/tool_$p.log")"
done
for p in f32 f64; do
    status=0
    python3 "$here/quarter_car_jax.py" --runs "$runs" --steps "$steps" --precision "$p" \
        --check "$work/tool_$p.arrow" --json ${peer_args[@]+"${peer_args[@]}"} \
        > "$work/peer_$p.json" || status=$?
    if [[ $status -ne 0 && $status -ne 1 ]]; then
        echo "compare.sh: the peer failed in $p (exit $status)" >&2
        exit "$status"
    fi
done

python3 - "$work" "$("$work/hydrogas" --version | head -n 1)" <<'EOF'
import json, sys
work, version = sys.argv[1], sys.argv[2]
peer = {p: json.load(open(f"{work}/peer_{p}.json")) for p in ("f32", "f64")}
tool = {p: float(open(f"{work}/tool_{p}.s").read()) for p in ("f32", "f64")}
r = peer["f32"]
run_steps = r["runs"] * r["steps"]
print(f"quarter-car, {r['runs']} runs x {r['steps']} steps ({run_steps:.3e} run-steps) on "
      f"{r['processor']} ({r['cores']} cores)")
print(f"tool: {version}, CPU engine, wall-clock with start-up and writing")
print(f"peer: JAX {r['jax']}, {r['devices']}, {r['arithmetic']} arithmetic, compile excluded")
print(f"{'':<10}{'tool s':>10}{'peer s':>10}{'tool/peer':>11}{'peer compile s':>16}  check")
for p in ("f32", "f64"):
    c = peer[p]["check"]
    worst = max(c["metrics"].items(), key=lambda kv: (not kv[1]["ok"], kv[1]["max_diff"]))
    verdict = "ok" if c["ok"] else "FAILED"
    run_s = peer[p]["run_s"]
    print(f"{p:<10}{tool[p]:>10.3f}{run_s:>10.3f}{tool[p] / run_s:>11.3f}"
          f"{peer[p]['compile_s']:>16.3f}  {verdict}: max diff {worst[1]['max_diff']:.1e}"
          f" ({worst[0]})")
sys.exit(0 if all(peer[p]["check"]["ok"] for p in peer) else 1)
EOF
