#!/usr/bin/env bash
# End-to-end test of deploy/slurm/ on a real Slurm cluster of one host (this machine).
#
#   sudo deploy/slurm/test-local-cluster.sh          # TOMP=path/to/tomp to test another binary
#
# As root: installs Debian's slurm-wlm and munge when missing, writes a slurm.conf for localhost in
# a temporary folder (one node with this machine's CPUs, no cgroups, no accounting database), starts
# munged, slurmctld and slurmd from there, and stops them on exit. Then, for the demo scenario
# (fixtures/scenarios/demo.toml, with chunk_size 10 so that each of the 4 shards has 17 chunks):
#   1. one process: `tomp generate` (the reference, timed);
#   2. deploy/slurm/submit.sh with N = 4: the array and the merge job (timed); the merged dataset
#      must equal the reference: every chunk's .npy files byte-identical, dataset.json equal up to
#      its shard field;
#   3. the same with a fault: one array task is requeued (`scontrol requeue`) while it runs, after
#      it has finished some chunks and before it has finished all; its rerun must report those
#      chunks as already complete and write only the rest, and the merge must still be identical.
# Fails (never skips) when something is missing. KEEP_TMP=1 keeps the temporary folder.
set -Eeuo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
export PATH=$PATH:/usr/sbin:/sbin
n=4                  # shards
chunk_size=10        # demo.toml: 675 queries -> 68 chunks -> 17 per shard
scenario_src=$repo/fixtures/scenarios/demo.toml
wait_limit=240       # seconds any one wait may take before the test fails

t_start=$(date +%s.%N)
elapsed() { awk -v a="$t_start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
log() { echo "[$(elapsed) s] $*"; }
fail() {
  echo "[$(elapsed) s] FAIL: $*" >&2
  exit 1
}

[[ $(id -u) -eq 0 ]] || fail "run as root: the test installs packages and runs slurmctld and slurmd as root"
[[ $(uname -s) == Linux ]] || fail "needs Linux"
command -v python3 >/dev/null || fail "python3 not found (used to compare dataset.json files)"

# --- tomp -------------------------------------------------------------------------------------------
if [[ -n ${TOMP:-} ]]; then
  [[ -x $TOMP ]] || fail "TOMP=$TOMP is not an executable file"
else
  TOMP=$repo/target/release/tomp
  if [[ ! -x $TOMP ]]; then
    command -v cargo >/dev/null || fail "$TOMP is missing and cargo is not on the PATH to build it"
    log "building $TOMP (cargo build --release -p tomp-cli)"
    (cd "$repo" && cargo build --release -p tomp-cli)
    [[ -x $TOMP ]] || fail "cargo build did not produce $TOMP"
  fi
fi
TOMP=$(realpath "$TOMP")

# --- packages ---------------------------------------------------------------------------------------
tmp_policy=
missing=()
for c in munged munge unmunge slurmctld slurmd sbatch squeue sinfo scontrol scancel; do
  command -v "$c" >/dev/null || missing+=("$c")
done
if ((${#missing[@]} > 0)); then
  log "installing slurm-wlm and munge (missing: ${missing[*]})"
  command -v apt-get >/dev/null || fail "apt-get not found: install slurm-wlm and munge by hand"
  # No service starts from the packages' scripts: this test starts its own daemons.
  if [[ ! -e /usr/sbin/policy-rc.d ]]; then
    tmp_policy=/usr/sbin/policy-rc.d
    printf '#!/bin/sh\nexit 101\n' >"$tmp_policy"
    chmod 755 "$tmp_policy"
  fi
  apt-get update -q >/dev/null || fail "apt-get update failed"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends slurm-wlm munge \
    >/dev/null || fail "apt-get install slurm-wlm munge failed"
  if [[ -n $tmp_policy ]]; then
    rm -f "$tmp_policy"
    tmp_policy=
  fi
  for c in "${missing[@]}"; do
    command -v "$c" >/dev/null || fail "$c still missing after installing slurm-wlm and munge"
  done
  log "installed"
fi
log "$(slurmctld -V), $(munged --version 2>&1 | awk '{print $1; exit}')"

# --- temporary cluster ------------------------------------------------------------------------------
# munged wants its socket folder (and the folders above) searchable by all, its key private.
tmp=$(mktemp -d /tmp/tomp-slurm.XXXXXX)
chmod 755 "$tmp"
mkdir -p "$tmp"/{etc,munge,munge-socket,state,spool,log,run}
chmod 700 "$tmp/munge"
chmod 755 "$tmp/munge-socket"
pids=()
names=()
ok=0
# A copy of the binary, so that a rebuild during the test changes nothing.
mkdir -p "$tmp/bin"
cp "$TOMP" "$tmp/bin/tomp"
log "tomp: $TOMP (copied to $tmp/bin/tomp)"
export TOMP=$tmp/bin/tomp

cleanup() {
  local rc=$?
  set +e
  if [[ -n ${SLURM_CONF:-} ]] && ((${#pids[@]} > 1)); then
    local jobs=()
    mapfile -t jobs < <(squeue -h -o %A 2>/dev/null | sort -u)
    ((${#jobs[@]} > 0)) && scancel "${jobs[@]}" 2>/dev/null && sleep 1
  fi
  local i
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    local p=${pids[i]}
    if kill -0 "$p" 2>/dev/null; then
      kill -TERM "$p" 2>/dev/null
      for _ in $(seq 50); do
        kill -0 "$p" 2>/dev/null || break
        sleep 0.1
      done
      kill -0 "$p" 2>/dev/null && kill -KILL "$p" 2>/dev/null
      wait "$p" 2>/dev/null
      echo "[$(elapsed) s] stopped ${names[i]} (pid $p)"
    fi
  done
  [[ -n $tmp_policy ]] && rm -f "$tmp_policy"
  if ((ok == 0)); then
    echo "---- last lines of the logs in $tmp ----" >&2
    for f in "$tmp"/log/* "$tmp"/{cluster,fault}/logs/*; do
      [[ -f $f ]] || continue
      echo "== $f" >&2
      tail -n 15 "$f" >&2
    done
    echo "[$(elapsed) s] FAILED (exit $rc); files kept in $tmp" >&2
    ((rc == 0)) && rc=1
  elif [[ ${KEEP_TMP:-0} == 1 ]]; then
    echo "[$(elapsed) s] files kept in $tmp"
  else
    rm -rf "$tmp"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'echo "[$(elapsed) s] FAIL: line $LINENO: $BASH_COMMAND" >&2' ERR
trap 'exit 130' INT TERM

# Waits until "$@" succeeds, polling every 0.2 s, for at most wait_limit seconds.
wait_for() {
  local what=$1
  shift
  local t0
  t0=$(date +%s)
  until "$@" >/dev/null 2>&1; do
    (($(date +%s) - t0 < wait_limit)) || fail "timed out after $wait_limit s waiting for $what"
    local i
    for ((i = 0; i < ${#pids[@]}; i++)); do
      kill -0 "${pids[i]}" 2>/dev/null || fail "${names[i]} exited (see $tmp/log/${names[i]}.log)"
    done
    sleep 0.2
  done
}

start() {
  local name=$1
  shift
  "$@" >"$tmp/log/$name.out" 2>&1 &
  pids+=($!)
  names+=("$name")
  log "started $name (pid $!)"
}

# munge: a key of our own, socket and logs in the temporary folder.
key=$tmp/munge/munge.key
if command -v mungekey >/dev/null; then
  mungekey --create --keyfile="$key"
else # munge before 0.5.14: create-munge-key writes /etc/munge/munge.key; the same by hand here
  dd if=/dev/urandom of="$key" bs=1024 count=1 status=none
fi
chown root:root "$key"
chmod 400 "$key"
sock=$tmp/munge-socket/munge.socket
start munged munged --foreground --key-file="$key" --socket="$sock" \
  --pid-file="$tmp/run/munged.pid" --log-file="$tmp/log/munged.log" --seed-file="$tmp/munge/seed"
wait_for "munged to answer on $sock" bash -c "munge -n -S '$sock' | unmunge -S '$sock'"

host=$(hostname -s)
cpus=$(nproc)
mem_mb=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
port=$((20000 + RANDOM % 20000))
export SLURM_CONF=$tmp/etc/slurm.conf
cat >"$SLURM_CONF" <<CONF
# One-host test cluster written by deploy/slurm/test-local-cluster.sh.
ClusterName=tomp-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# cred_expire also sets how long a requeued job waits before it starts again (default 120 s).
AuthInfo=socket=$sock,cred_expire=10
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=600
KillWait=5
InactiveLimit=0
MailProg=/bin/true
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/run/slurmctld.pid
SlurmdPidFile=$tmp/run/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
log "slurm.conf: $SLURM_CONF (node $host, $cpus CPUs, ${mem_mb} MB, ports $port and $((port + 1)))"

start slurmctld slurmctld -D -f "$SLURM_CONF"
wait_for "slurmctld to answer (scontrol ping)" bash -c 'scontrol ping | grep -q UP'
start slurmd slurmd -D -f "$SLURM_CONF"
wait_for "node $host to be idle (sinfo)" bash -c "sinfo -h -n '$host' -o %T | grep -qx idle"
log "sinfo: $(sinfo -h -o '%P %a %D %T %C %N' | tr -s ' ')"

# --- the scenario -----------------------------------------------------------------------------------
# A copy beside a copy of the robots (the URDF path in the scenario is relative), with small chunks.
mkdir -p "$tmp/fixtures/scenarios"
cp -r "$repo/fixtures/robots" "$tmp/fixtures/robots"
scenario=$tmp/fixtures/scenarios/demo.toml
sed "s/^chunk_size = .*/chunk_size = $chunk_size/" "$scenario_src" >"$scenario"
grep -qx "chunk_size = $chunk_size" "$scenario" || fail "could not set chunk_size in $scenario"

# --- 1. one process ---------------------------------------------------------------------------------
log "one process: tomp generate --scenario demo.toml (chunk_size $chunk_size)"
t0=$(date +%s.%N)
"$TOMP" generate --scenario "$scenario" --out "$tmp/one" --quiet 2>&1 | sed 's/^/    /'
t_one=$(since "$t0")
chunks=$(find "$tmp/one/chunks" -mindepth 1 -maxdepth 1 -name 'c*' | wc -l)
((chunks >= 2 * n)) || fail "the reference has $chunks chunks; each of the $n shards needs several"
log "one process: $chunks chunks in $t_one s"

owned() { # chunks that shard $1 owns
  local c k=$1 m=0
  for ((c = k; c < chunks; c += n)); do m=$((m + 1)); done
  echo "$m"
}
chunk_count() { # complete chunks in shard folder $1 (0 before it exists)
  if [[ -d $1/chunks ]]; then
    find "$1/chunks" -mindepth 1 -maxdepth 1 -name 'c*' | wc -l
  else
    echo 0
  fi
}

# Compares a merged dataset with the reference.
compare() {
  local ref=$1 got=$2
  [[ -f $got/dataset.json ]] || fail "$got/dataset.json missing"
  local a b
  a=$(cd "$ref/chunks" && ls)
  b=$(cd "$got/chunks" && ls)
  [[ $a == "$b" ]] || fail "$got: chunk folders differ from the one-process run"
  local c f files=0
  for c in $a; do
    [[ $(cd "$ref/chunks/$c" && ls) == "$(cd "$got/chunks/$c" && ls)" ]] ||
      fail "$got/chunks/$c: other files than the one-process run"
    for f in "$ref/chunks/$c"/*.npy; do
      cmp -s "$f" "$got/chunks/$c/${f##*/}" || fail "$got/chunks/$c/${f##*/} differs from $f"
      files=$((files + 1))
    done
  done
  cmp -s "$ref/robot.urdf" "$got/robot.urdf" || fail "$got/robot.urdf differs"
  python3 - "$ref/dataset.json" "$got/dataset.json" <<'PY' || fail "$got/dataset.json differs beyond its shard field"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for m in (a, b):
    m.pop("shard")
sys.exit(0 if a == b else 1)
PY
  local how="equal up to the shard field"
  cmp -s "$ref/dataset.json" "$got/dataset.json" && how="byte-identical"
  log "identical: $got = one process ($(echo "$a" | wc -w) chunks, $files .npy files byte-identical, dataset.json $how)"
}

# True once a task of array $1 runs (or all have left the queue).
tasks_started() {
  [[ -n $(squeue -h -j "$1" -t RUNNING -o %A) || -z $(squeue -h -j "$1" -o %A) ]]
}

# Prints the array's tasks and the merge job as Slurm lists them.
show_jobs() {
  squeue -h -j "$1,$2" -o '%i %A %j %T %r' | while read -r id jid name state reason; do
    log "  squeue: $id (job $jid) $name $state $reason"
  done
}

# Waits until the array $1 and the merge job $2 have left the queue, then checks that every task
# and the merge completed with exit code 0.
wait_done() {
  local array=$1 merge=$2 t0
  t0=$(date +%s)
  while [[ -n $(squeue -h -j "$array,$merge" -o %A 2>/dev/null) ]]; do
    (($(date +%s) - t0 < wait_limit)) || fail "jobs $array and $merge still queued after $wait_limit s"
    sleep 0.2
  done
  local line id jid st ec tasks=0
  while read -r line; do
    jid=$(sed -n 's/.*\bJobId=\([0-9]*\).*/\1/p' <<<"$line")
    id=$(sed -n 's/.*ArrayJobId=\([0-9]*\) ArrayTaskId=\([0-9]*\).*/\1_\2/p' <<<"$line")
    st=$(sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' <<<"$line")
    ec=$(sed -n 's/.* ExitCode=\([0-9:]*\).*/\1/p' <<<"$line")
    log "  scontrol: ${id:-?} (job $jid) $st exit $ec"
    [[ $st == COMPLETED && $ec == 0:0 ]] || fail "array task ${id:-$jid} ended $st exit $ec"
    tasks=$((tasks + 1))
  done < <(scontrol -o show job "$array")
  ((tasks == n)) || fail "scontrol shows $tasks tasks of array $array, expected $n"
  line=$(scontrol -o show job "$merge")
  st=$(sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' <<<"$line")
  ec=$(sed -n 's/.* ExitCode=\([0-9:]*\).*/\1/p' <<<"$line")
  log "  scontrol: merge job $merge $st exit $ec"
  [[ $st == COMPLETED && $ec == 0:0 ]] || fail "merge job $merge ended $st exit $ec"
}

# The counts in the last report line of tomp generate for shard $2 in log $1:
# "OWNED ALREADY_COMPLETE WRITTEN SECONDS".
report_of() {
  local line
  line=$(grep "shard $2/$n: " "$1" | tail -n 1) || fail "$1: no report line of tomp generate"
  sed -n 's/.* \([0-9]*\) chunks owned, \([0-9]*\) already complete, \([0-9]*\) written;.* in \([0-9.]*\) s$/\1 \2 \3 \4/p' \
    <<<"$line"
}

submit() { # submit OUTDIR -> "ARRAY MERGE"
  "$repo/deploy/slurm/submit.sh" "$scenario" "$1" "$n" --cpus-per-task=1 2> >(sed 's/^/    /' >&2)
}

# --- 2. the local cluster ---------------------------------------------------------------------------
out=$tmp/cluster
log "cluster: deploy/slurm/submit.sh demo.toml $out $n --cpus-per-task=1"
t0=$(date +%s.%N)
read -r array merge < <(submit "$out")
[[ $array =~ ^[0-9]+$ && $merge =~ ^[0-9]+$ ]] || fail "submit.sh printed no job ids"
log "cluster: array job $array, merge job $merge"
wait_for "tasks of array $array to start" tasks_started "$array"
show_jobs "$array" "$merge"
wait_done "$array" "$merge"
t_cluster=$(since "$t0")
log "cluster: merged in $t_cluster s (submit to merge job done)"
written_total=0 task_times=''
for ((k = 0; k < n; k++)); do
  read -r own kept written secs < <(report_of "$out/logs/shard-$k.log" "$k")
  log "  ${array}_$k: $own chunks owned, $kept already complete, $written written in $secs s"
  [[ $own == "$(owned "$k")" && $kept == 0 && $written == "$own" ]] || fail "shard $k: unexpected counts"
  written_total=$((written_total + written))
  task_times+="${task_times:+, }$secs"
done
((written_total == chunks)) || fail "the shards wrote $written_total chunks, expected $chunks"
compare "$tmp/one" "$out/merged"

# --- 3. requeue one task mid-run --------------------------------------------------------------------
out=$tmp/fault
log "fault: deploy/slurm/submit.sh demo.toml $out $n --cpus-per-task=1, then requeue a running task"
read -r array merge < <(submit "$out")
[[ $array =~ ^[0-9]+$ && $merge =~ ^[0-9]+$ ]] || fail "submit.sh printed no job ids"
log "fault: array job $array, merge job $merge"
# The first task seen running with at least one and at most half of its chunks finished is
# requeued (half: far from its end, so that the requeue surely lands while it runs). A task that
# gets past half before it is seen is passed over for the next one.
target='' target_jid='' at_requeue=''
t0=$(date +%s)
for ((k = 0; k < n; k++)); do
  [[ -z $target ]] || break
  own=$(owned "$k")
  while :; do
    (($(date +%s) - t0 < wait_limit)) || fail "task ${array}_$k did not run within $wait_limit s"
    if ! line=$(squeue -h -j "${array}_$k" -o '%T %A' 2>/dev/null); then
      sleep 0.2 # slurmctld busy: ask again
      continue
    fi
    read -r st jid <<<"$line"
    have=$(chunk_count "$out/shard-$k")
    if [[ $st == RUNNING ]] && ((have >= 1 && 2 * have <= own)); then
      scontrol requeue "${array}_$k" || fail "scontrol requeue ${array}_$k failed"
      target=$k target_jid=$jid at_requeue=$have
      log "fault: scontrol requeue ${array}_$k (job $jid): it was RUNNING with $have of $own chunks"
      break
    fi
    if [[ -z $st || $st == COMPLETING ]] || ((2 * have > own)); then
      log "fault: task ${array}_$k got past half its chunks before it was seen; trying the next task"
      break
    fi
    sleep 0.05
  done
done
[[ -n $target ]] || fail "no task was caught running mid-way (each task too fast?)"
# After the kill: the chunks that attempt 1 finished.
# PENDING (not RUNNING, not COMPLETING) once slurmd has reported attempt 1's processes gone.
wait_for "task ${array}_$target to be PENDING again" \
  bash -c "[[ \$(squeue -h -j '${array}_$target' -o %T) == PENDING ]]"
before=$(chunk_count "$out/shard-$target")
log "fault: ${array}_$target is $(squeue -h -j "${array}_$target" -o '%T (%r)') with $before of $(owned "$target") chunks"
show_jobs "$array" "$merge"
wait_done "$array" "$merge"
restarts=$(scontrol -o show job "${array}_$target" | sed -n 's/.*\bRestarts=\([0-9]*\).*/\1/p')
log "fault: scontrol show job ${array}_$target: Restarts=$restarts"
[[ $restarts == 1 ]] || fail "task ${array}_$target was not restarted exactly once (Restarts=$restarts)"
tlog=$out/logs/shard-$target.log
grep -E "^generate.sh: task|shard $target/$n: " "$tlog" | sed 's/^/    /'
attempts=$(grep -c '^generate.sh: task' "$tlog" || true)
reports=$(grep -c "shard $target/$n: " "$tlog" || true)
((attempts == 2 && reports == 1)) ||
  fail "$tlog: expected 2 starts and 1 report (the killed attempt reports nothing), got $attempts and $reports"
written_total=0
for ((k = 0; k < n; k++)); do
  read -r own kept written secs < <(report_of "$out/logs/shard-$k.log" "$k")
  log "  ${array}_$k: $own chunks owned, $kept already complete, $written written in $secs s"
  if ((k == target)); then
    ((kept == before && kept >= 1 && written >= 1 && kept + written == own)) ||
      fail "shard $k: after the requeue expected $before already complete and $((own - before)) written"
  else
    [[ $kept == 0 && $written == "$own" ]] || fail "shard $k: unexpected counts"
  fi
  written_total=$((written_total + written))
done
# Every chunk finished exactly once: attempt 1 of the requeued task finished $before, the final
# attempts wrote the rest.
((written_total + before == chunks)) ||
  fail "chunks finished: $written_total + $before (before the requeue), expected $chunks"
log "fault: $before chunks from before the requeue + $written_total written by the final attempts = $chunks: none solved twice"
compare "$tmp/one" "$out/merged"

ok=1
log "SUMMARY"
log "  machine: $(lscpu | sed -n 's/^Model name: *//p' | head -n 1), $cpus CPUs"
log "  demo.toml, $chunks chunks of $chunk_size queries:"
log "    one process (tomp generate):                  $t_one s"
log "    local Slurm cluster, N = $n, 1 CPU per task:   $t_cluster s (submit to merged; tasks $task_times s)"
log "  merged datasets identical to the one-process run: yes (both runs)"
log "  requeue of ${array}_$target (job $target_jid) with $at_requeue chunks done: rerun kept $before, wrote $(($(owned "$target") - before))"
log "PASS in $(elapsed) s"
