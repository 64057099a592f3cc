#!/usr/bin/env bash
# Behaviour-equivalence runs: the same commands on the same seeds in a checkout, outputs under CHECKOUT/data
# (LFD_DATA), to compare two versions of the code with experiments/compare_outputs.py.
#
#   bash experiments/equivalence.sh CHECKOUT [collect] [lasa] [push] [tower]    # default: all four
#
# CHECKOUT needs its own .venv (pip install -e ".[dev]"); the LASA files come from $LFD_LASA (default ../shared/lasa).
# About 40 minutes of one core for all four parts.
set -uo pipefail
cd "$1"; shift
parts=("$@"); [ ${#parts[@]} -eq 0 ] && parts=(collect lasa push tower)
export MUJOCO_GL=egl MPLBACKEND=Agg LFD_DATA="$PWD/data"
. .venv/bin/activate
N="nice -n 10"
for p in "${parts[@]}"; do
  echo "=== $p start $(date +%T)"
  case $p in
    collect) $N lfd collect pushes --object brick --surface wood --n 30 --seed 0 --out data/equiv/collect30/pushes.h5 ;;
    lasa) $N python benchmarks/lasa_benchmark.py --lasa "${LFD_LASA:-../shared/lasa}" --method both --out data/equiv/lasa ;;
    push)
      for os in brick:wood duck:rubber ball:rubber; do o=${os%:*}; s=${os#*:}
        $N lfd collect pushes --object $o --surface $s --n 80 --distance-range 0.02 0.12 --keep-reachable --seed 11 --out data/push_planning/pushes/${o}_${s}/pushes.h5
        $N lfd collect pushes --object $o --surface $s --n 36 --distance-range 0.005 0.04 --keep-reachable --seed 12 --image-hz 0 --out data/push_planning/pushes_short/${o}_${s}/pushes.h5
        $N lfd collect pushes --object $o --surface $s --n 60 --distance-range -0.05 0.005 --keep-reachable --seed 13 --image-hz 0 --out data/push_planning/pushes_nudge/${o}_${s}/pushes.h5
      done
      $N python experiments/push_to_models.py
      $N python experiments/push_to_eval.py --seed 2 --out data/equiv/push_to_eval_seed2 ;;
    tower)
      $N lfd build-tower --seed 0 --out data/equiv/tower_first
      $N python experiments/tower_eval.py --seeds 0 19 --strategies height --out data/equiv/tower_eval ;;
  esac
  echo "=== $p end $(date +%T) rc=$?"
done
