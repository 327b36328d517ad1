#!/usr/bin/env bash
# Evolve on a Ray cluster of one machine: start it, run `evolve --backend ray` on it, stop it.
#
#     bash examples/ray_cluster.sh [OUT]          # OUT: the run folder (default out/ray_cluster)
#
# Every socket of this cluster is on 127.0.0.1, with token authentication on
# (tests/test_examples.py checks both). A real cluster is started without the one-machine
# mode, `ray start --head` on one machine and `ray start --address HEAD_IP:6379` on each
# other one, on a private network behind a firewall (docs/ray.md, "Starting a cluster");
# the evolve line is unchanged. Without any
# cluster, `--backend ray` starts a Ray of its own for the one command, as ray.init() does.
# With FROG_EXAMPLE_QUICK=1 the budget is seconds (how `make test` runs it).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-.venv-bpy45/bin/python}
OUT=${1:-out/ray_cluster}
if [ "${FROG_EXAMPLE_QUICK:-}" = 1 ]; then
    BUDGET=(--generations 1 --hidden 4 --subpop-size 4 --trials 2)
else
    BUDGET=(--generations 5)  # the paper's Table 2 otherwise: 100 networks a generation
fi

# Ray keeps its sockets and logs in a temp dir of its own here (short: socket paths),
# so that this script's commands find this cluster and no other one on the machine.
RAY_TMPDIR=$(mktemp -d /tmp/rayXXXXXX)
export RAY_TMPDIR
# Loopback only: Ray's one-machine mode (its default on macOS and Windows) takes 127.0.0.1
# as the node's address, so every Ray process binds to it; without it Ray replaces
# `--node-ip-address 127.0.0.1` by this machine's network address and its servers listen
# on all interfaces. The driver below needs it too (it resolves 127.0.0.1 the same way).
export RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0
# Token authentication stays on: a fresh token for this cluster alone, readable by this
# user only, in the temp dir (Ray reads RAY_AUTH_TOKEN_PATH; ~/.ray is left alone).
export RAY_AUTH_MODE=token
export RAY_AUTH_TOKEN_PATH="$RAY_TMPDIR/auth_token"
(umask 077 && "$PYTHON" -c 'import secrets; print(secrets.token_hex(32))' > "$RAY_AUTH_TOKEN_PATH")
free_port() {
    "$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
PORT=$(free_port)
CLIENT_PORT=$(free_port)

# 1. Start the head node (the whole cluster here), in its own process group. `ray stop`
#    would stop every Ray on this machine; this script stops only the one it started.
setsid "$(dirname "$PYTHON")/ray" start --head --block --port "$PORT" --node-ip-address 127.0.0.1 \
    --ray-client-server-port "$CLIENT_PORT" --num-cpus 2 --include-dashboard false \
    --dashboard-host 127.0.0.1 --disable-usage-stats > "$RAY_TMPDIR/head.log" 2>&1 &
HEAD=$!
stop_cluster() {
    kill -TERM -- "-$HEAD" 2> /dev/null || true
    wait "$HEAD" 2> /dev/null || true
    rm -rf "$RAY_TMPDIR"
}
trap stop_cluster EXIT
until grep -q "Ray runtime started" "$RAY_TMPDIR/head.log"; do
    if ! kill -0 "$HEAD" 2> /dev/null; then cat "$RAY_TMPDIR/head.log"; exit 1; fi
    sleep 0.5
done
echo "ray_cluster: a Ray cluster at 127.0.0.1:$PORT"

# 2. Evolve on it. RAY_ADDRESS names the cluster, so `--backend ray` needs no --address
#    (--address 127.0.0.1:$PORT says the same). The result equals --backend local's, bit for bit.
rm -rf "$OUT"
RAY_ADDRESS="127.0.0.1:$PORT" "$PYTHON" -m frog_addon evolve --preset paper --mode muscle \
    --seed 1 "${BUDGET[@]}" --out "$OUT" --backend ray

# 3. The cluster stops when this script ends (the trap above).
echo "ray_cluster: the run is in $OUT"
