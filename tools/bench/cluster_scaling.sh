#!/usr/bin/env bash
# obsfm extract + match on one rendered block in one process and under
# mpirun with 1, 2, ... ranks on this machine: wall time of each stage and
# what went over MPI (per image, per pair), the databases compared.
#   tools/bench/cluster_scaling.sh [WORKDIR] [RANKS...]   (default: 1 2)
# BLOCK_ARGS: obsfm_render_block flags (default: 3 strips x 6 exposures of
# the five-camera rig at 1000 x 667 px, 90 images). The ranks are not bound
# to cores (--bind-to none): each takes the node's cores over its ranks.
set -euo pipefail
cd "$(dirname "$0")/../.."
work=${1:-/tmp/obsfm-cluster-bench}
shift || true
ranks_list=("${@:-1 2}")
obsfm=${OBSFM_BIN:-build/obsfm}
mkdir -p "$work"
block="$work/block"
if [ ! -f "$block/pos.csv" ]; then
  build/tools/obsfm_render_block --out "$block" ${BLOCK_ARGS:-} > /dev/null
fi
inputs=(--images "$block/images" --pos "$block/pos.csv" --rig "$block/rig.json")
"$obsfm" -v 0 pairs "${inputs[@]}" --out "$work/pairs" > /dev/null
images=$(($(wc -l < "$block/pos.csv") - 1))
pairs=$(grep -vc '^#' "$work/pairs/pairs.txt")
echo "block: $images images, $pairs pairs (MST-Expansion), $(nproc) cores"

seconds() { echo "$(date +%s.%N) - $1" | bc; }
stage() {  # label, launcher prefix, database
  local label=$1 db=$3 start
  # shellcheck disable=SC2086
  read -r -a launch <<< "$2"
  rm -f "$db"
  start=$(date +%s.%N)
  "${launch[@]}" "$obsfm" -v 0 extract "${inputs[@]}" --database "$db" \
    > "$db.extract.log" 2>&1
  local extract_s; extract_s=$(seconds "$start")
  start=$(date +%s.%N)
  "${launch[@]}" "$obsfm" -v 0 match --database "$db" \
    --pairs "$work/pairs/pairs.txt" > "$db.match.log" 2>&1
  local match_s; match_s=$(seconds "$start")
  printf "%-22s extract %7.2f s  match %7.2f s\n" "$label" "$extract_s" "$match_s"
  grep -h '^cluster:' "$db.extract.log" "$db.match.log" | sed 's/^/    /' || true
}

stage "one process" "" "$work/plain.db"
export OMPI_MCA_btl_vader_single_copy_mechanism=none
for n in ${ranks_list[@]}; do
  stage "mpirun -np $n" "mpirun --oversubscribe --allow-run-as-root --bind-to none -np $n" \
    "$work/np$n.db"
  # The same contents as one process (row order aside).
  for t in cameras images keypoints descriptors matches two_view_geometries; do
    a=$(sqlite3 "$work/plain.db" "SELECT * FROM $t ORDER BY 1" | md5sum)
    b=$(sqlite3 "$work/np$n.db" "SELECT * FROM $t ORDER BY 1" | md5sum)
    [ "$a" = "$b" ] || echo "    $t differs from one process's"
  done
done
