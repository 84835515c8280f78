#!/usr/bin/env bash
# `adversar reproduce --slurm` against a real Slurm: installs Debian's Slurm and munge when missing,
# starts a one-node cluster on localhost (controller, node daemon, munge), runs the tests of
# `cli/tests/slurm.rs` on it, and on exit stops exactly the daemons it started, by their PIDs.
#
# `scripts/test-slurm.sh --shell` starts the cluster and opens a shell with SLURM_CONF set instead;
# `scripts/test-slurm.sh --install` installs what is missing and stops.
set -euo pipefail
cd "$(dirname "$0")/.."

need_install=()
for bin in sbatch slurmctld slurmd munged; do
  command -v "$bin" >/dev/null 2>&1 || [ -x "/usr/sbin/$bin" ] || need_install+=("$bin")
done
if [ ${#need_install[@]} -gt 0 ]; then
  echo "installing Debian's slurmctld slurmd slurm-client munge (missing: ${need_install[*]})"
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "test-slurm: no apt-get to install Slurm; install slurmctld, slurmd, slurm-client and munge" >&2
    exit 1
  fi
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get install -y -q slurmctld slurmd slurm-client munge >/dev/null ||
    { $sudo apt-get update -q >/dev/null && $sudo apt-get install -y -q slurmctld slurmd slurm-client munge >/dev/null; }
fi
[ "${1:-}" = "--install" ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
  echo "test-slurm: the one-node cluster runs its daemons as root (SlurmUser=root); run as root" >&2
  exit 1
fi

D="$(mktemp -d /tmp/adversar-slurm.XXXXXX)"
mkdir -p "$D/state" "$D/spool" "$D/log"
H="$(hostname -s)"
started=()
stop_daemons() {
  # Exactly the daemons started here, by the PIDs they wrote or we recorded; never by name.
  for pidfile in "$D/slurmd.pid" "$D/slurmctld.pid"; do
    [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
  done
  for pid in "${started[@]}"; do
    kill "$pid" 2>/dev/null || true
  done
  sleep 1
  rm -rf "$D"
}
trap stop_daemons EXIT

cat >"$D/slurm.conf" <<CONF
ClusterName=adversar-test
SlurmctldHost=$H
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/log/ctld.log
SlurmdLogFile=$D/log/d.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
ReturnToService=2
MinJobAge=3600
KillWait=30
# A requeued task waits out the job credential's lifetime before it starts again (slurm.conf(5),
# cred_expire: 120 s by default); 30 s is ample to launch a task on one node and saves the time-limit
# test a minute and a half.
AuthInfo=cred_expire=30
NodeName=$H CPUs=$(nproc) RealMemory=16000 State=UNKNOWN
PartitionName=main Nodes=$H Default=YES MaxTime=INFINITE State=UP
CONF

# munge: a key owned by the munge user; a munged of our own unless one already answers.
if ! munge -n </dev/null >/dev/null 2>&1; then
  [ -f /etc/munge/munge.key ] || dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge
  chmod 400 /etc/munge/munge.key
  before="$(pgrep -x munged || true)"
  su -s /bin/sh munge -c /usr/sbin/munged
  for pid in $(pgrep -x munged); do
    grep -qx "$pid" <<<"$before" || started+=("$pid")
  done
fi

export SLURM_CONF="$D/slurm.conf"
/usr/sbin/slurmctld -f "$SLURM_CONF"
/usr/sbin/slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do
  sinfo -h -o '%t' 2>/dev/null | grep -q idle && break
  sleep 1
done
if ! sinfo -h -o '%t' | grep -q idle; then
  echo "test-slurm: the one-node cluster did not come up; its logs:" >&2
  tail -n 20 "$D/log/ctld.log" "$D/log/d.log" >&2 || true
  exit 1
fi
echo "one-node Slurm cluster up on $H ($(nproc) CPUs), SLURM_CONF=$SLURM_CONF"

if [ "${1:-}" = "--shell" ]; then
  bash -i
  exit 0
fi

# The workspace's one native build, as test.sh and test-browser.sh build it, so nothing compiles again: a
# release build of the CLI alone resolves other features and recompiled candle, four minutes on
# two cores for tests that time nothing.
ADVERSAR_SLURM_TEST_DIR="$PWD/target/slurm-test" \
  cargo test --workspace --locked --test slurm -- --ignored --test-threads 1 --nocapture
