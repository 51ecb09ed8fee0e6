#!/usr/bin/env bash
# The out folder's lock (cli/out_folder_lock.hpp): a run into a folder another run holds fails
# at once naming the holder; shards of one run share a folder but not a shard; a finished run
# leaves no lock file. This shell holds, with flock(1) on its own descriptors, the locks a
# running toho would.
# Usage: out_lock_checks.sh TOHO WORK_DIR
set -euo pipefail
toho=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
out="$work/out"
mkdir -p "$out"
run() { "$toho" generate --backend cpu --frames 3 --quiet --format npz --out "$out" "$@"; }

# A whole run holds the folder exclusively: another whole run, or a shard, fails at once.
echo "pid 4242, a run over all requests" >"$out/.toho.lock"
exec 8<"$out/.toho.lock"
flock -x 8
for args in "" "--shard 0/2"; do
  # shellcheck disable=SC2086
  if message=$(run $args 2>&1); then echo "FAIL: a run beside a held folder succeeded ($args)"; exit 1; fi
  grep -q "is in use by another toho generate (pid 4242, a run over all requests)" <<<"$message" ||
    { echo "FAIL: the message does not name the holder: $message"; exit 1; }
done
exec 8<&-
test ! -e "$out/request_0.npz" || { echo "FAIL: a refused run wrote outputs"; exit 1; }

# Shard 0 of 2 is running (shared folder lock, its own shard lock): shard 1 runs, shard 0 does not.
exec 8<"$out/.toho.lock" 9>"$out/.toho-shard-0-of-2.lock"
flock -s 8
flock -x 9
run --shard 1/2 --frames 3 --requests <(printf '{"id": 1}\n') ||
  { echo "FAIL: shard 1/2 could not run beside shard 0/2"; exit 1; }
if message=$(run --shard 0/2 --requests <(printf '{"id": 0}\n') 2>&1); then
  echo "FAIL: shard 0/2 ran twice at once"; exit 1
fi
grep -q "is in use by another toho generate (a run over it); shard 0/2 cannot run beside it" <<<"$message" ||
  { echo "FAIL: the message does not say which shard is held: $message"; exit 1; }
exec 8<&- 9>&-
rm "$out/.toho-shard-0-of-2.lock"  # made by this shell, not by a toho run

# Done and unheld: the next run takes the folder, and leaves no lock files behind.
run --force
ls -A "$out" | grep -q '\.lock$' && { echo "FAIL: lock files left: $(ls -A "$out")"; exit 1; }
echo "out lock checks passed"
