#!/bin/bash
# deploy/slurm/toho-array.sbatch on a real one-node Slurm cluster (Debian's slurm-wlm and munge,
# started here and stopped at the end): an array job of 4 tasks over 64 requests, one task
# killed mid-run, the array resubmitted (its --resume finishes what is missing); the union of
# the outputs must equal a one-process run byte for byte. Needs root (the daemons run as root
# in a scratch folder). Exit 77 when slurm-wlm cannot be installed.
#   tests/deploy/slurm_array_check.sh TOHO SOURCE_DIR WORK_DIR [ON]
# Without ON (ctest's TOHO_SLURM_TEST) or TOHO_SLURM_TEST=1 in the environment it is skipped
# (77): it installs packages and runs daemons, which a CI machine may not allow.
set -euo pipefail
toho=$(readlink -f "$1")
source_dir=$(readlink -f "$2")
work=$3
if [ "${4:-OFF}" != "ON" ] && [ "${TOHO_SLURM_TEST:-0}" != "1" ]; then
  echo "SKIPPED: opt-in (cmake -DTOHO_SLURM_TEST=ON or TOHO_SLURM_TEST=1)"
  exit 77
fi
if ! command -v slurmctld > /dev/null || ! command -v munged > /dev/null; then
  if [ "$(id -u)" -ne 0 ] || ! DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge > /dev/null 2>&1; then
    echo "SKIPPED: slurm-wlm and munge are not installed and cannot be"
    exit 77
  fi
fi
rm -rf "$work"
mkdir -p "$work/state" "$work/spool"
work=$(readlink -f "$work")
host=$(hostname)
cat > "$work/slurm.conf" <<CONF
ClusterName=tohotest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
SlurmctldPort=6917
SlurmdPort=6918
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=2 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
mkdir -p /run/munge
chown munge:munge /run/munge 2> /dev/null || true
started_munge=0
if ! munge -n > /dev/null 2>&1; then
  su -s /bin/sh munge -c "/usr/sbin/munged" 2> /dev/null || /usr/sbin/munged --force
  started_munge=1
fi
stop() {
  [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2> /dev/null || true
  [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2> /dev/null || true
  [ "$started_munge" -eq 1 ] && pkill -x munged 2> /dev/null || true
}
trap stop EXIT
slurmctld
slurmd
for _ in $(seq 30); do sinfo -h -o %t 2> /dev/null | grep -q idle && break; sleep 1; done
sinfo -h -o %t | grep -q idle || { echo "the Slurm node did not come up"; tail "$work"/*.log; exit 1; }

/usr/bin/python3 -c 'import json, sys
with open(sys.argv[1], "w") as f:
    for i in range(64): f.write(json.dumps({"seed": i, "task": ["lift", "pour"][i % 2]}) + "\n")' "$work/requests.jsonl"
flags=(--backend cpu --fps 120 --format npz,json)
"$toho" generate --requests "$work/requests.jsonl" --out "$work/reference" --quiet "${flags[@]}"

submit() {
  TOHO=$toho sbatch --parsable --chdir="$work" --array=0-3 --cpus-per-task=1 --mem=0 --output="$work/task-%A_%a.log" \
    "$source_dir/deploy/slurm/toho-array.sbatch" "$work/requests.jsonl" "$work/out" "${flags[@]}"
}
wait_job() {
  for _ in $(seq 600); do [ -z "$(squeue -h -r -j "$1" 2> /dev/null)" ] && return 0; sleep 0.5; done
  echo "job $1 did not finish"; exit 1
}
job=$(submit)
# Kill task 2 mid-run: once it runs and has written a request (ids 2, 6, ... are its).
killed=0
for _ in $(seq 600); do
  if squeue -h -r -j "${job}_2" -t R 2> /dev/null | grep -q . &&
     grep -q '"id":\(2\|6\|10\|14\),' "$work/out/manifest.jsonl" 2> /dev/null; then
    scancel --signal=KILL "${job}_2"
    killed=1
    break
  fi
  sleep 0.1
done
[ "$killed" -eq 1 ] || { echo "task 2 never ran to be killed"; exit 1; }
wait_job "$job"
first=$(ls "$work/out" | grep -c '\.npz$' || true)
job2=$(submit)
wait_job "$job2"

/usr/bin/python3 - "$work/reference" "$work/out" "$first" <<'PY'
import filecmp, os, sys
ref, out, first = sys.argv[1], sys.argv[2], int(sys.argv[3])
names = sorted(f for f in os.listdir(ref) if f != "manifest.jsonl")
got = sorted(f for f in os.listdir(out) if f != "manifest.jsonl" and ".tmp." not in f)
assert got == names, (len(got), len(names), sorted(set(names) ^ set(got))[:5])
same = [f for f in names if filecmp.cmp(os.path.join(ref, f), os.path.join(out, f), shallow=False)]
assert len(same) == len(names), f"{len(names) - len(same)} files differ, e.g. {sorted(set(names) - set(same))[:3]}"
assert 48 <= first < 64, f"{first} of 64 npz after the first array: expected tasks 0, 1, 3 whole and task 2 cut short"
print(f"slurm: {first} of 64 requests after the first array (task 2 killed mid-run), all 64 after the resubmission, "
      f"{len(names)} files equal to a one-process run byte for byte")
PY
echo "slurm array checks passed"
