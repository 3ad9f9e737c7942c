#!/bin/sh
# Quarry's k-d regions as a Slurm job array (docs/distributed.md).
# PLAN, INPUT and OUT must be on a file system every node sees.
#   PLAN=/shared/pit-plan INPUT=/shared/pit.xyz OUT=/shared/pit.tss sh slurm-regions.sh
# Optional: REGIONS (most points per region, default auto), MARGIN (spacings),
# AT_ONCE (most region tasks running at once, default 32), QUARRY (the binary).
set -eu
: "${PLAN:?set PLAN to the plan folder}" "${INPUT:?set INPUT to the points}" "${OUT:?set OUT to the surface}"
QUARRY=${QUARRY:-quarry}
AT_ONCE=${AT_ONCE:-32}

# 1. Plan (here, on the submitting node; it reads the input once and writes the files).
set -- --plan "$PLAN" --regions "${REGIONS:-auto}"
[ -n "${MARGIN:-}" ] && set -- "$@" --margin "$MARGIN"
"$QUARRY" points2tss "$@" "$INPUT"
N=$(jq '.regions | length' "$PLAN/manifest.json")

# 2. One array task per region, index in SLURM_ARRAY_TASK_ID.
array=$(sbatch --parsable --job-name=quarry-regions --array="0-$((N - 1))%$AT_ONCE" \
    --cpus-per-task=1 --mem=1G --output="$PLAN/slurm-%A_%a.log" \
    --wrap="exec $QUARRY points2tss --region '$PLAN' \$SLURM_ARRAY_TASK_ID")

# 3. The merge, once every region task has succeeded.
merge=$(sbatch --parsable --job-name=quarry-merge --dependency="afterok:$array" \
    --cpus-per-task=2 --mem=4G --output="$PLAN/slurm-merge-%j.log" \
    --wrap="exec $QUARRY points2tss --merge '$PLAN' -o '$OUT'")
echo "regions: job $array ($N tasks); merge: job $merge -> $OUT"
