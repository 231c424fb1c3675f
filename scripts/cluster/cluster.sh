#!/usr/bin/env bash
# A single-node SLURM cluster (munge, slurmdbd on MariaDB, slurmctld, slurmd) and an MLflow
# tracking server on PostgreSQL, on 127.0.0.1 only, for `repro run -m hydra/launcher=submitit_slurm`
# and the cluster tests (tests/test_cluster.py, docs/cluster.md). Run as root on Debian 12.
#
#   scripts/cluster/cluster.sh install          apt-get the Debian packages (slurm-wlm, slurmdbd, munge,
#                                               mariadb-server, postgresql)
#   scripts/cluster/cluster.sh up               start whatever is not running (idempotent)
#   scripts/cluster/cluster.sh check            is every part up? exit 1 naming the first that is not
#   scripts/cluster/cluster.sh down             stop every daemon (state is kept: job ids go on)
#   scripts/cluster/cluster.sh env              the settings in force (scripts/cluster/cluster.env)
#   scripts/cluster/cluster.sh mlflow-start DB PORT   an extra server on a fresh database DB (tests)
#   scripts/cluster/cluster.sh mlflow-stop PORT [DB]  stop it (and drop DB)
#
# Systemd is not needed (apt starts no service on these machines): each daemon is started here,
# and every wait is bounded by REPRO_CLUSTER_WAIT_S.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PROJECT="$(cd "$HERE/../.." && pwd)"
REPRO_VENV="${REPRO_VENV:-$PROJECT/.venv}"
MARK="# written by repro scripts/cluster/cluster.sh"

# Settings: cluster.env, each overridable by an environment variable of the same name.
SETTINGS=()
while IFS='=' read -r key value; do
    [[ -z "$key" || "$key" == \#* ]] && continue
    SETTINGS+=("$key")
    if [[ -z "${!key:-}" ]]; then printf -v "$key" '%s' "$value"; fi
    export "${key?}"
done < "$HERE/cluster.env"

D="$REPRO_CLUSTER_DIR"
LOG="$D/log"
PIDS="$D/run"
PG_BIN="/usr/lib/postgresql/$REPRO_PG_VERSION/bin"
MLFLOW_ARTIFACTS="$D/mlflow-artifacts"

die() { echo "cluster: $*" >&2; exit 1; }
say() { echo "cluster: $*"; }

need_root() { [[ $(id -u) -eq 0 ]] || die "must run as root (it starts system daemons)"; }

# wait_for SECONDS DESCRIPTION LOGFILE COMMAND...: poll COMMAND every 0.5 s; on timeout fail
# with the last lines of LOGFILE.
wait_for() {
    local limit=$1 what=$2 logfile=$3; shift 3
    local deadline=$((SECONDS + limit))
    until "$@" >/dev/null 2>&1; do
        if ((SECONDS >= deadline)); then
            echo "cluster: $what did not come up within ${limit} s; last lines of $logfile:" >&2
            tail -n 20 "$logfile" >&2 2>/dev/null || true
            exit 1
        fi
        sleep 0.5
    done
}

pid_alive() { [[ -s "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

# stop_pid PIDFILE NAME: SIGTERM, up to 20 s, then SIGKILL.
stop_pid() {
    local pidfile=$1 name=$2 pid
    pid_alive "$pidfile" || { rm -f "$pidfile"; return 0; }
    pid=$(cat "$pidfile")
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
    if kill -0 "$pid" 2>/dev/null; then
        say "$name ($pid) ignored SIGTERM for 20 s; killing it"
        kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$pidfile"
    say "$name stopped"
}

# ---------------------------------------------------------------------------------- install

cmd_install() {
    need_root
    # No /run on these machines: adduser (slurm's postinst) needs /run/adduser.
    mkdir -p /run
    export DEBIAN_FRONTEND=noninteractive
    # chromium: the report's browser checks (tests/test_report.py), which CI must not skip
    local pkgs=(munge slurm-wlm slurmdbd mariadb-server "postgresql-$REPRO_PG_VERSION" postgresql-common curl chromium)
    local installed
    installed=$(dpkg-query -W -f='${Status}\n' "${pkgs[@]}" 2>/dev/null | grep -c "install ok installed" || true)
    if [[ "$installed" -ne ${#pkgs[@]} ]]; then
        apt-get update -qq || die "apt-get update failed"
        apt-get install -y -qq "${pkgs[@]}" >/dev/null || apt-get -f install -y -qq >/dev/null \
            || die "apt-get install ${pkgs[*]} failed"
    fi
    for exe in munged slurmctld slurmd slurmdbd sbatch sacct mariadbd "$PG_BIN/postgres"; do
        command -v "$exe" >/dev/null || die "installed, but $exe is missing"
    done
    say "packages installed: ${pkgs[*]}"
}

# ---------------------------------------------------------------------------------- munge

munge_ok() { munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; }

munge_up() {
    if munge_ok; then return 0; fi
    [[ -s /etc/munge/munge.key ]] || { mungekey --create --keyfile=/etc/munge/munge.key && chown munge:munge /etc/munge/munge.key; }
    mkdir -p /run/munge && chown munge:munge /run/munge && chmod 755 /run/munge
    runuser -u munge -- /usr/sbin/munged --force
    wait_for 10 munged /var/log/munge/munged.log munge_ok
    say "munged up"
}

# ---------------------------------------------------------------------------------- MariaDB (slurmdbd's store)

MYSQL_SOCKET=/run/mysqld/mysqld.sock

mariadb_ok() { mariadb-admin --socket="$MYSQL_SOCKET" ping; }

mariadb_up() {
    if mariadb_ok >/dev/null 2>&1; then return 0; fi
    mkdir -p /run/mysqld && chown mysql:mysql /run/mysqld
    [[ -d /var/lib/mysql/mysql ]] || mariadb-install-db --user=mysql --datadir=/var/lib/mysql >/dev/null
    # skip-networking: the socket only, no TCP port at all.
    setsid runuser -u mysql -- /usr/sbin/mariadbd --skip-networking --socket="$MYSQL_SOCKET" \
        --pid-file=/run/mysqld/mysqld.pid >>"$LOG/mariadb.log" 2>&1 < /dev/null &
    wait_for "$REPRO_CLUSTER_WAIT_S" mariadb "$LOG/mariadb.log" mariadb_ok
    # slurmdbd connects as the Unix user slurm through the socket (no password anywhere).
    mariadb --socket="$MYSQL_SOCKET" -e "CREATE USER IF NOT EXISTS 'slurm'@'localhost' IDENTIFIED VIA unix_socket;
        GRANT ALL PRIVILEGES ON slurm_acct_db.* TO 'slurm'@'localhost';" \
        || die "could not create the MariaDB user slurm (see $LOG/mariadb.log)"
    say "mariadb up (socket $MYSQL_SOCKET, no TCP)"
}

# ---------------------------------------------------------------------------------- SLURM

# write_if_ours FILE MODE: stdin to FILE, unless FILE exists and was not written by this script.
write_if_ours() {
    local file=$1 mode=$2 tmp
    if [[ -e "$file" ]] && ! grep -qF "$MARK" "$file"; then
        die "$file exists and was not written by this script; move it away to let it write its own"
    fi
    tmp=$(mktemp "$file.XXXXXX")
    cat >"$tmp"
    chmod "$mode" "$tmp"
    chown slurm:slurm "$tmp"
    mv "$tmp" "$file"
}

write_slurm_conf() {
    # The node as slurmd detects it (CPUs and memory of this machine).
    local detected cpus mem
    detected=$(slurmd -C | head -n 1)
    cpus=$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$detected")
    mem=$(sed -n 's/.* RealMemory=\([0-9]*\).*/\1/p' <<<"$detected")
    [[ -n "$cpus" && -n "$mem" ]] || die "could not read CPUs/RealMemory from 'slurmd -C': $detected"
    mkdir -p /etc/slurm
    # The node is called localhost so that NoInAddrAny binds every daemon to 127.0.0.1.
    write_if_ours /etc/slurm/slurm.conf 644 <<EOF
$MARK (node: $detected)
ClusterName=$REPRO_SLURM_CLUSTER
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=slurm
SlurmctldPort=$REPRO_SLURMCTLD_PORT
SlurmdPort=$REPRO_SLURMD_PORT
AuthType=auth/munge
CommunicationParameters=NoInAddrAny,NoCtldInAddrAny
StateSaveLocation=$D/slurmctld
SlurmdSpoolDir=$D/slurmd
SlurmctldPidFile=$PIDS/slurmctld.pid
SlurmdPidFile=$PIDS/slurmd.pid
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$LOG/slurmd.log
# single node, no cgroups
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
# submitit polls sacct: accounting is required
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
AccountingStoragePort=$REPRO_SLURMDBD_PORT
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
# an impossible request is refused at sbatch instead of pending forever
EnforcePartLimits=ALL
ReturnToService=2
MailProg=/bin/true
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=$REPRO_SLURM_PARTITION Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
    # slurmdbd refuses a slurmdbd.conf readable by others.
    write_if_ours /etc/slurm/slurmdbd.conf 600 <<EOF
$MARK
AuthType=auth/munge
DbdHost=localhost
DbdAddr=127.0.0.1
DbdPort=$REPRO_SLURMDBD_PORT
CommunicationParameters=NoInAddrAny
SlurmUser=slurm
LogFile=$LOG/slurmdbd.log
PidFile=$PIDS/slurmdbd.pid
StorageType=accounting_storage/mysql
StorageHost=localhost
StorageUser=slurm
StorageLoc=slurm_acct_db
EOF
}

sacct_ok() { sacct -n -X --starttime now-1minutes >/dev/null; }
sinfo_idle() { [[ $(sinfo -h -n localhost -o '%t') =~ ^(idle|mix|alloc)$ ]]; }

slurm_up() {
    mkdir -p "$D/slurmctld" "$D/slurmd"
    chown slurm:slurm "$D/slurmctld" "$LOG" "$PIDS"
    write_slurm_conf
    if ! pid_alive "$PIDS/slurmdbd.pid"; then
        /usr/sbin/slurmdbd
        wait_for "$REPRO_CLUSTER_WAIT_S" slurmdbd "$LOG/slurmdbd.log" sacctmgr -n show cluster
        say "slurmdbd up"
    fi
    # The cluster must be known to slurmdbd before slurmctld registers with it.
    if [[ -z $(sacctmgr -n -P show cluster "$REPRO_SLURM_CLUSTER" format=cluster) ]]; then
        sacctmgr -i add cluster "$REPRO_SLURM_CLUSTER" >/dev/null || die "sacctmgr add cluster failed"
    fi
    if ! pid_alive "$PIDS/slurmctld.pid"; then
        /usr/sbin/slurmctld
        wait_for "$REPRO_CLUSTER_WAIT_S" slurmctld "$LOG/slurmctld.log" scontrol ping
        say "slurmctld up"
    fi
    if ! pid_alive "$PIDS/slurmd.pid"; then
        /usr/sbin/slurmd -N localhost
        say "slurmd started"
    fi
    wait_for "$REPRO_CLUSTER_WAIT_S" "node localhost (idle in sinfo)" "$LOG/slurmd.log" sinfo_idle
    wait_for "$REPRO_CLUSTER_WAIT_S" "sacct (accounting)" "$LOG/slurmdbd.log" sacct_ok
    say "slurm up: $(sinfo -h -o '%P %D %t %c CPUs %m MB')"
}

# ---------------------------------------------------------------------------------- PostgreSQL + MLflow

pg_ok() { "$PG_BIN/pg_isready" -q -h 127.0.0.1 -p "$REPRO_PG_PORT"; }
psql_q() { runuser -u postgres -- psql -h 127.0.0.1 -p "$REPRO_PG_PORT" -v ON_ERROR_STOP=1 -tAq "$@"; }

postgres_up() {
    if pg_ok; then return 0; fi
    mkdir -p /run/postgresql && chown postgres:postgres /run/postgresql
    if ! pg_lsclusters -h | awk '{print $1, $2}' | grep -qx "$REPRO_PG_VERSION $REPRO_PG_CLUSTER"; then
        # trust: nothing listens beyond loopback, and this is a throw-away test store.
        pg_createcluster "$REPRO_PG_VERSION" "$REPRO_PG_CLUSTER" --port "$REPRO_PG_PORT" --start-conf=manual \
            -- --auth=trust >/dev/null || die "pg_createcluster $REPRO_PG_VERSION $REPRO_PG_CLUSTER failed"
        # (pg_conftool and pg_createcluster -o mangle the quotes of an address: a conf.d file instead)
        echo "listen_addresses = '127.0.0.1'" >"/etc/postgresql/$REPRO_PG_VERSION/$REPRO_PG_CLUSTER/conf.d/repro.conf"
    fi
    pg_ctlcluster "$REPRO_PG_VERSION" "$REPRO_PG_CLUSTER" start \
        || die "pg_ctlcluster start failed; see /var/log/postgresql/postgresql-$REPRO_PG_VERSION-$REPRO_PG_CLUSTER.log"
    wait_for "$REPRO_CLUSTER_WAIT_S" postgresql "/var/log/postgresql/postgresql-$REPRO_PG_VERSION-$REPRO_PG_CLUSTER.log" pg_ok
    say "postgresql up on 127.0.0.1:$REPRO_PG_PORT"
}

# a probe: its answer is its exit status (a first probe before the server runs must print nothing)
mlflow_health() { curl -fs -o /dev/null "http://127.0.0.1:$1/health"; }

# mlflow_start DB PORT FRESH: a server on database DB (created; dropped first when FRESH=1).
mlflow_start() {
    local db=$1 port=$2 fresh=$3 pidfile="$PIDS/mlflow-$2.pid" logfile="$LOG/mlflow-$2.log"
    [[ "$db" =~ ^[a-z_][a-z0-9_]*$ ]] || die "database name '$db': expected lower-case letters, digits, _"
    [[ -x "$REPRO_VENV/bin/mlflow" ]] || die "$REPRO_VENV/bin/mlflow missing: run 'make venv' first"
    "$REPRO_VENV/bin/python" -c "import psycopg2" 2>/dev/null \
        || die "psycopg2 is not installed in $REPRO_VENV (requirements.lock pins psycopg2-binary): run 'make venv'"
    if mlflow_health "$port"; then
        pid_alive "$pidfile" && return 0
        die "something not started by this script answers on 127.0.0.1:$port; stop it or set REPRO_MLFLOW_PORT"
    fi
    if [[ "$fresh" == 1 ]]; then psql_q -c "DROP DATABASE IF EXISTS $db WITH (FORCE)"; fi
    if [[ -z $(psql_q -c "SELECT 1 FROM pg_database WHERE datname = '$db'") ]]; then
        psql_q -c "CREATE DATABASE $db" || die "could not create database $db"
    fi
    mkdir -p "$MLFLOW_ARTIFACTS/$db"
    # job execution off: the server starts in ~10 s instead of ~30 s (docs/tracking.md)
    MLFLOW_SERVER_ENABLE_JOB_EXECUTION=false setsid "$REPRO_VENV/bin/mlflow" server \
        --backend-store-uri "postgresql+psycopg2://postgres@127.0.0.1:$REPRO_PG_PORT/$db" \
        --artifacts-destination "$MLFLOW_ARTIFACTS/$db" \
        --host 127.0.0.1 --port "$port" --workers "$REPRO_MLFLOW_WORKERS" \
        >>"$logfile" 2>&1 < /dev/null &
    echo $! >"$pidfile"
    wait_for "$REPRO_CLUSTER_WAIT_S" "mlflow server on port $port" "$logfile" mlflow_health "$port"
    say "mlflow server up: http://127.0.0.1:$port (database $db)"
}

# The server runs as its own session (setsid): stop the whole group (uvicorn workers too).
mlflow_stop() {
    local port=$1 pidfile="$PIDS/mlflow-$1.pid" pid
    pid_alive "$pidfile" || { rm -f "$pidfile"; return 0; }
    pid=$(cat "$pidfile")
    kill -- "-$pid" 2>/dev/null || kill "$pid" 2>/dev/null || true
    for _ in $(seq 40); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
    kill -0 "$pid" 2>/dev/null && kill -9 -- "-$pid" 2>/dev/null || true
    rm -f "$pidfile"
    say "mlflow server on port $port stopped"
}

# ---------------------------------------------------------------------------------- commands

cmd_up() {
    need_root
    mkdir -p "$LOG" "$PIDS"
    munge_up
    mariadb_up
    slurm_up
    postgres_up
    mlflow_start "$REPRO_MLFLOW_DB" "$REPRO_MLFLOW_PORT" 0
    say "all up; tracking URI http://127.0.0.1:$REPRO_MLFLOW_PORT, partition $REPRO_SLURM_PARTITION"
}

cmd_check() {
    local bad=0
    check() {
        local what=$1; shift
        if "$@" >/dev/null 2>&1; then echo "ok    $what"; else echo "DOWN  $what"; bad=1; fi
    }
    check munge munge_ok
    check "mariadb (slurmdbd's store)" mariadb_ok
    check "slurmctld (scontrol ping)" scontrol ping
    check "node localhost idle (sinfo)" sinfo_idle
    check "accounting (sacct)" sacct_ok
    check "postgresql 127.0.0.1:$REPRO_PG_PORT" pg_ok
    check "mlflow server http://127.0.0.1:$REPRO_MLFLOW_PORT/health" mlflow_health "$REPRO_MLFLOW_PORT"
    if ((bad)); then echo "cluster: not everything is up; 'make cluster-up' starts it" >&2; return 1; fi
}

cmd_down() {
    need_root
    local f
    for f in "$PIDS"/mlflow-*.pid; do [[ -e "$f" ]] && mlflow_stop "$(basename "$f" .pid | cut -d- -f2)"; done
    stop_pid "$PIDS/slurmd.pid" slurmd
    stop_pid "$PIDS/slurmctld.pid" slurmctld
    stop_pid "$PIDS/slurmdbd.pid" slurmdbd
    if mariadb_ok >/dev/null 2>&1; then mariadb-admin --socket="$MYSQL_SOCKET" shutdown && say "mariadb stopped"; fi
    if pg_ok; then pg_ctlcluster "$REPRO_PG_VERSION" "$REPRO_PG_CLUSTER" stop && say "postgresql stopped"; fi
    stop_pid /run/munge/munged.pid munged
}

cmd_env() { for key in "${SETTINGS[@]}"; do echo "$key=${!key}"; done; echo "REPRO_VENV=$REPRO_VENV"; }

case "${1:-}" in
    install) cmd_install ;;
    up) cmd_up ;;
    check) cmd_check ;;
    down) cmd_down ;;
    env) cmd_env ;;
    mlflow-start) need_root; [[ $# -eq 3 ]] || die "usage: $0 mlflow-start DATABASE PORT"
                  mkdir -p "$LOG" "$PIDS"; postgres_up; mlflow_start "$2" "$3" 1 ;;
    mlflow-stop) [[ $# -eq 2 || $# -eq 3 ]] || die "usage: $0 mlflow-stop PORT [DATABASE to drop]"
                 mlflow_stop "$2"
                 if [[ $# -eq 3 ]]; then
                     [[ "$3" != "$REPRO_MLFLOW_DB" ]] || die "refusing to drop the main tracking database $3"
                     [[ "$3" =~ ^[a-z_][a-z0-9_]*$ ]] || die "database name '$3': expected lower-case letters, digits, _"
                     psql_q -c "DROP DATABASE IF EXISTS $3 WITH (FORCE)" && rm -rf "${MLFLOW_ARTIFACTS:?}/$3"
                     say "database $3 dropped"
                 fi ;;
    *) echo "usage: $0 {install|up|check|down|env|mlflow-start DATABASE PORT|mlflow-stop PORT [DATABASE]}" >&2; exit 2 ;;
esac
