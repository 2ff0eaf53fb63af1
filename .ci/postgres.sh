#!/usr/bin/env bash
# A throwaway PostgreSQL server for the tuning tests: data, log and unix socket in DIR, TCP only
# on 127.0.0.1 at a free port, trust authentication, superuser "postgres", one database.
#
#   url=$(.ci/postgres.sh start DIR)   # prints postgresql+psycopg://postgres@127.0.0.1:PORT/DB
#   .ci/postgres.sh stop DIR           # stops the server (if any) and removes DIR
#
# DB is $ESSGG_TEST_POSTGRES_DB (default essgg_test). As root the server runs as the postgres
# system user, since initdb refuses to run as root. Needs initdb on the PATH and python3.
set -euo pipefail

usage="usage: $0 start|stop DIR"
action=${1:?$usage}
dir=${2:?$usage}
db=${ESSGG_TEST_POSTGRES_DB:-essgg_test}

as_server_user() {
    # from DIR: the postgres user may not be allowed into the caller's working directory
    if [ "$(id -u)" = 0 ]; then
        (cd "$dir" && runuser -u postgres -- "$@")
    else
        (cd "$dir" && "$@")
    fi
}

free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

case $action in
start)
    initdb=$(command -v initdb) || { echo "$0: initdb is not on the PATH (install the PostgreSQL server, e.g. apt-get install postgresql)" >&2; exit 1; }
    bin=$(dirname "$(readlink -f "$initdb")")  # pg_ctl and createdb of the same version
    mkdir -p "$dir"
    dir=$(cd "$dir" && pwd)
    if [ "$(id -u)" = 0 ]; then chown postgres "$dir"; fi
    as_server_user "$bin/initdb" -D "$dir/data" -U postgres -A trust -E UTF8 --no-sync \
        >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
    port=
    for _ in 1 2 3; do  # another process may take the free port before the server binds it
        candidate=$(free_port)
        if as_server_user "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 30 -o \
            "-c listen_addresses=127.0.0.1 -p $candidate -k $dir -c fsync=off -c full_page_writes=off" \
            start >/dev/null; then
            port=$candidate
            break
        fi
    done
    if [ -z "$port" ]; then
        echo "$0: PostgreSQL did not start; the end of $dir/server.log:" >&2
        tail -n 20 "$dir/server.log" >&2
        exit 1
    fi
    as_server_user "$bin/createdb" -h "$dir" -p "$port" -U postgres "$db"
    echo "postgresql+psycopg://postgres@127.0.0.1:$port/$db"
    ;;
stop)
    if [ -f "$dir/data/postmaster.pid" ]; then
        bin=$(dirname "$(readlink -f "$(command -v pg_ctl)")")
        as_server_user "$bin/pg_ctl" -D "$dir/data" -m fast -w -t 30 stop >/dev/null || true
    fi
    rm -rf "$dir"
    ;;
*)
    echo "$usage" >&2
    exit 2
    ;;
esac
