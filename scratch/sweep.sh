#!/bin/bash
# usage: scratch/sweep.sh scenario group [extra --set args]
scen=$1; grp=$2; shift 2
for o in board_eraser glue_bottle glue_stick mouse stapler; do
  r=$(.venv/bin/tacframe run examples/sim-$scen.yaml --json --quiet --set world.object=$o --set task.ablation=$grp "$@" 2>/dev/null)
  echo "$o $(echo "$r" | python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["outcome"], d["reason"], "err=%.1f slip=%.1f F=%.2f t=%.1f wall=%.2f upd=%d" % (d["final_error_deg"], d["max_slip_mm"], d.get("final_force_n",0), d["duration_s"], d["wall_s"], d.get("optimiser_updates",0)))')"
done
