#!/bin/bash
# The Slurm path of `cmg bench` for real (docs/bench.md, "Slurm job array"): starts a one-node
# Slurm cluster on this machine (munge + slurmctld + slurmd, loopback only, everything in a
# temporary folder), submits a small sweep as a job array with bench/slurm/bench_array.sbatch,
# waits, merges the shards with `cmg bench report`, runs the same sweep unsharded, and checks that
# both hold the same runs with the same results and path files. Stops the daemons and removes the
# folder on exit.
#   tests/slurm/slurm_array_test.sh [CMG]      (CMG: the executable, default build/cmg)
# Needs root (the daemons; apt-get installs slurmctld, slurmd and munge when missing). With
# --if-enabled (CTest) it exits 77 (skipped) unless CMG_SLURM_TEST=1.
set -euo pipefail

if [[ "${1:-}" == --if-enabled ]]; then
  shift
  if [[ "${CMG_SLURM_TEST:-}" != 1 ]]; then
    echo "SKIP: set CMG_SLURM_TEST=1 to start a Slurm cluster (ctest -L slurm)"
    exit 77
  fi
fi
SRC=$(cd "$(dirname "$0")/../.." && pwd)
CMG=$(realpath "${1:-$SRC/build/cmg}")
[[ -x "$CMG" ]] || { echo "error: no cmg executable at $CMG" >&2; exit 2; }
[[ $(id -u) == 0 ]] || { echo "error: needs root (the Slurm and munge daemons)" >&2; exit 2; }

missing=()
for package in slurmctld slurmd munge; do
  dpkg -s "$package" > /dev/null 2>&1 || missing+=("$package")
done
if ((${#missing[@]})); then
  echo "installing ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
fi

WORK=$(mktemp -d /tmp/cmg-slurm.XXXXXX)
# munged wants every folder above its socket searchable by all, its key folder private.
chmod 755 "$WORK"
mkdir -m 755 "$WORK/munge"
mkdir -m 700 "$WORK/munge-key"
mkdir "$WORK/state" "$WORK/spool"
daemons=()
cleanup() {
  local code=$?
  for pid in "${daemons[@]}"; do kill "$pid" 2> /dev/null || true; done
  [[ -f "$WORK/munge/munged.pid" ]] && kill "$(cat "$WORK/munge/munged.pid")" 2> /dev/null || true
  for pid in "${daemons[@]}"; do wait "$pid" 2> /dev/null || true; done
  if [[ $code != 0 && -n "${CMG_SLURM_KEEP:-}" ]]; then
    echo "kept $WORK"
  else
    rm -rf "$WORK"
  fi
  exit $code
}
trap cleanup EXIT
trap 'exit 130' INT TERM
fail() {
  echo "FAIL: $1" >&2
  for log in "$WORK"/munge/munged.log "$WORK"/*.log "$WORK"/*.out; do
    [[ -f "$log" ]] && { echo "--- $log (last lines)" >&2; tail -n 15 "$log" >&2; }
  done
  exit 1
}
# Waits up to $1 seconds for the command after it to succeed.
wait_for() {
  local seconds=$1
  shift
  for ((i = 0; i < seconds * 2; ++i)); do
    "$@" && return 0
    sleep 0.5
  done
  return 1
}

mungekey --create --keyfile="$WORK/munge-key/munge.key"
munged --key-file="$WORK/munge-key/munge.key" --seed-file="$WORK/munge-key/munged.seed" \
  --socket="$WORK/munge/munge.socket" --pid-file="$WORK/munge/munged.pid" \
  --log-file="$WORK/munge/munged.log" || fail "munged did not start"

# Ports above the usual Slurm ones, so a real cluster's daemons on this machine do not clash.
port=$((20000 + RANDOM % 20000))
host=$(hostname -s)
export SLURM_CONF="$WORK/slurm.conf"
# No cgroups (proctrack/linuxproc, task/none): they need a writable cgroup tree, which a
# container rarely has. No accounting: job states come from scontrol.
cat > "$SLURM_CONF" << EOF
ClusterName=cmgtest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$WORK/munge/munge.socket
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/slurmctld.pid
SlurmdPidFile=$WORK/slurmd.pid
SlurmctldLogFile=$WORK/slurmctld.log
SlurmdLogFile=$WORK/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
MinJobAge=600
MailProg=/bin/true
NodeName=cmgnode NodeAddr=127.0.0.1 NodeHostname=$host CPUs=2 RealMemory=4000 State=UNKNOWN
PartitionName=cmgtest Nodes=cmgnode Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i -f "$SLURM_CONF" > "$WORK/slurmctld.out" 2>&1 &
daemons+=($!)
wait_for 30 scontrol ping > /dev/null 2>&1 || fail "slurmctld does not answer"
slurmd -D -f "$SLURM_CONF" -N cmgnode > "$WORK/slurmd.out" 2>&1 &
daemons+=($!)
node_idle() { [[ $(sinfo -h -n cmgnode -o %T 2> /dev/null) == idle ]]; }
wait_for 60 node_idle || fail "node cmgnode is not idle: $(sinfo -h -n cmgnode -o '%T %E' 2>&1)"
echo "slurm: one-node cluster up (slurmctld port $port, node cmgnode)"

# A small sweep: a generated puzzle, two planners x two seeds, an iteration budget rather than a
# time limit so every run is deterministic (the same path bytes wherever it runs).
cat > "$WORK/peg.json" << 'EOF'
{"name": "peg", "units": "puzzle units",
 "puzzle": {"type": "peg_in_hole", "parameters": {"clearance": 0.02}}}
EOF
cat > "$WORK/spec.json" << EOF
{"name": "slurm-test", "instances": ["$WORK/peg.json"], "planners": ["cmg", "rrt"],
 "seeds": 2, "time_limit_s": 120, "grace_s": 30, "threads": 1, "jobs": 1,
 "params": {"sdf-resolution": 64, "samples": 2000, "max-iterations": 150,
            "validation-resolution": 0.005, "cache-dir": "$WORK/cache"}}
EOF

# The array tasks run in slurmd's process group, not this shell's: on a shared machine they get
# its CPU priority (nice 10, and a lower autogroup weight) through a wrapper of the same cmg.
cat > "$WORK/cmg-nice" << EOF
#!/bin/sh
echo 10 > /proc/self/autogroup 2> /dev/null
exec nice -n 10 "$CMG" "\$@"
EOF
chmod +x "$WORK/cmg-nice"

started=$(date +%s)
# Two array tasks of one CPU each; --mem and --time override the script's production values.
job=$(cd "$WORK" && CMG="$WORK/cmg-nice" sbatch --parsable --array=1-2 --cpus-per-task=1 --mem=1G \
  --time=00:20:00 --output="$WORK/task-%A_%a.out" "$SRC/bench/slurm/bench_array.sbatch" \
  "$WORK/spec.json" "$WORK/sweep") || fail "sbatch refused the job"
echo "slurm: submitted array job $job"
job_done() { [[ -z $(squeue -h -j "$job" 2> /dev/null) ]]; }
wait_for 900 job_done || fail "job $job still queued or running after 900 s"
states=$(scontrol -o show job "$job" | grep -o 'JobState=[A-Z]* .*ExitCode=[0-9:]*' |
  sed 's/JobState=\([A-Z]*\).*ExitCode=\([0-9:]*\)/\1 \2/' | sort | uniq -c)
echo "slurm: array tasks done in $(($(date +%s) - started)) s:" $states
[[ $(scontrol -o show job "$job" | grep -c 'JobState=COMPLETED .*ExitCode=0:0') == 2 ]] ||
  fail "the array tasks did not both complete with exit 0"

"$CMG" bench report "$WORK"/sweep/shard-* --out "$WORK/merged" > "$WORK/merge.log" 2>&1 ||
  fail "bench report (merge) failed: $(cat "$WORK/merge.log")"
"$CMG" bench run "$WORK/spec.json" --out "$WORK/local" --no-progress > "$WORK/local.log" 2>&1 ||
  fail "the unsharded sweep failed: $(cat "$WORK/local.log")"

# Same runs, same results (every field but times, memory, host and dates), same path files.
python3 - "$WORK" << 'EOF' || fail "the merged report differs from the unsharded one"
import glob, hashlib, json, os, sys
work = sys.argv[1]
varying = {"wall_s", "max_rss_mb", "time_s", "cpu_s", "times", "started_at", "finished_at", "host"}
def results(sweep):
    out = {}
    for f in glob.glob(os.path.join(sweep, "runs", "*", "result.json")):
        r = json.load(open(f))
        out[r["run_id"]] = {k: v for k, v in r.items() if k not in varying}
    return out
def paths(sweeps):
    out = {}
    for sweep in sweeps:
        for f in glob.glob(os.path.join(sweep, "runs", "*", "*.path")):
            run = os.path.basename(os.path.dirname(f))
            out[run] = hashlib.sha256(open(f, "rb").read()).hexdigest()
    return out
merged, local = results(os.path.join(work, "merged")), results(os.path.join(work, "local"))
ok = True
if sorted(merged) != sorted(local) or len(local) != 4:
    print("runs differ: merged", sorted(merged), "local", sorted(local)); ok = False
for run in sorted(set(merged) & set(local)):
    for key in sorted(set(merged[run]) | set(local[run])):
        if merged[run].get(key) != local[run].get(key):
            print(run, key, "merged", merged[run].get(key), "local", local[run].get(key)); ok = False
shard_paths = paths(glob.glob(os.path.join(work, "sweep", "shard-*")))
local_paths = paths([os.path.join(work, "local")])
if shard_paths != local_paths:
    print("path files differ:", shard_paths, local_paths); ok = False
solved = sum(1 for r in local.values() if r.get("solved"))
statuses = ", ".join(sorted(f"{r['label']} s{r['seed']} {r['status']}" for r in local.values()))
print(f"compare: {len(local)} runs ({solved} solved: {statuses}), {len(local_paths)} path files: "
      + ("merged == unsharded" if ok else "DIFFERENT"))
sys.exit(0 if ok else 1)
EOF
echo "PASS: Slurm array sweep merged equals the unsharded sweep ($(($(date +%s) - started)) s)"
