#!/usr/bin/env bash
# The main job (make run): the paper's engagement with the new and the worn lining through
# the full node suite in lockstep (profile player -> dynamics <-> thermal, recorder on every
# topic), two bags under bags/, the inspect report of each and the comparison plots.
#   bash scripts/run_main.sh            # after scripts/setup.sh (make run does both)
# ROS_DOMAIN_ID is yours (default 0); DDS stays on this machine unless you set
# ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET.
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$top"
# shellcheck disable=SC1091
source scripts/env.sh

stamp="$(date +%Y%m%d-%H%M%S)"
results="results/main-$stamp"
mkdir -p "$results"
run_suite="install/clutch_bringup/lib/clutch_bringup/run_suite"
inspect="install/clutch_bag/lib/clutch_bag/inspect"

say() { printf '\n\033[1m[run]\033[0m %s\n' "$*"; }

run_engagement() {   # lining
  local name="engagement_$1-$stamp"
  say "engagement, $1 lining: full node suite in lockstep (bags/$name)"
  "$run_suite" "engagement_$1" --output-dir bags --name "$name"
  bags+=("bags/$name")
}

bags=()
for lining in new worn; do
  run_engagement "$lining"
done

for bag in "${bags[@]}"; do
  say "inspect report $bag"
  "$inspect" report --no-progress "$bag" | tee "$results/report-$(basename "$bag").txt"
done

say "inspect compare (new vs worn): plots into $results"
"$inspect" compare --no-progress -o "$results" "${bags[@]}" | tee "$results/compare.txt"

say "done"
echo "  bags:    ${bags[*]}"
echo "  reports: $results/report-*.txt, $results/compare.txt"
echo "  plots:   $results/*.png"
echo "  node logs and parameters: bags/engagement_*-$stamp.run/"
echo "  next (from any directory): source $top/scripts/env.sh, then"
echo "        resimulate $top/${bags[0]} --lining worn"
echo "        run_suite engagement_worn   ($top/install/clutch_bringup/lib/clutch_bringup/run_suite)"
