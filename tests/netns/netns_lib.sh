# Two-host test harness (bash, sourced by the tests of tests/netns/). See tests/netns/README.md.
#
#   source netns_lib.sh
#   netns_init ID               # namespaces rmcnet-r-ID-PID (robot) and rmcnet-w-ID-PID (workstation), a veth
#                               # pair 10.231.ID.1/24 (robot) <-> 10.231.ID.2/24 (workstation), lo and veth up;
#                               # everything is removed on exit (trap), and by a detached guardian if this shell
#                               # is killed with SIGKILL (ctest timeout), and stale leftovers of dead runs at start.
#   netns_bg NAME robot|ws CMD...   # starts CMD in a namespace in the background, log $NETNS_OUT/NAME.log
#   netns_wait NAME [TIMEOUT_S]     # waits for it; returns its exit code (124 on timeout)
#   netns_alive NAME                # 0 if still running
#   netns_kill NAME [SIGNAL]        # signal it (default KILL) and reap it
#   netns_loss P                    # drop P % of the packets on the robot's veth, both directions (nftables
#                                   # numgen random mod 100 < P); netns_loss 0 removes the rules
#   netns_link_down / netns_link_up # ip link set ... down / up (robot end; the workstation end loses carrier)
#   netns_multicast_off             # ip link set dev V multicast off, both ends
#   netns_ping COUNT                # UDP round trips robot -> workstation (echo server); prints replies
#   netns_mark NAME                 # appends NAME,<wall clock ns> to $NETNS_OUT/marks.csv
#   netns_skip REASON               # exit 77 (ctest SKIP_RETURN_CODE) with the reason
#   netns_fail REASON               # exit 1 with the reason
# Exit codes: 0 pass, 1 fail, 77 skip (no root / no CAP_NET_ADMIN / no ip or nft).

NETNS_SKIP=77
NETNS_HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
declare -A NETNS_PIDS=()
NETNS_CREATED=()

netns_log() { printf '[netns %s] %s\n' "$(date -u +%H:%M:%S.%3N)" "$*" >&2; }
netns_skip() { printf 'SKIP: %s\n' "$*" >&2; exit "$NETNS_SKIP"; }
netns_fail() { printf 'FAIL: %s\n' "$*" >&2; exit 1; }

netns_now_ns() {
  # bash 5 $EPOCHREALTIME (microseconds) is the wall clock the probe stamps samples with, without a fork.
  local t=${EPOCHREALTIME/./}
  printf '%s000' "$t"
}

netns_mark() { printf '%s,%s\n' "$1" "$(netns_now_ns)" >>"$NETNS_OUT/marks.csv"; netns_log "mark $1"; }

# Removes the namespaces of runs whose shell is gone (a test killed with SIGKILL before its guardian ran).
netns_remove_stale() {
  local ns pid
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}' | grep -E '^rmcnet-[rw]-[0-9]+-[0-9]+$'); do
    pid=${ns##*-}
    if ! kill -0 "$pid" 2>/dev/null; then
      netns_log "removing stale namespace $ns (its test, pid $pid, is gone)"
      netns_delete "$ns"
    fi
  done
}

netns_delete() {
  local ns=$1 p
  for p in $(ip netns pids "$ns" 2>/dev/null); do kill -9 "$p" 2>/dev/null; done
  for _ in 1 2 3 4 5 6 7 8 9 10; do
    [ -z "$(ip netns pids "$ns" 2>/dev/null)" ] && break
    sleep 0.2
  done
  ip netns del "$ns" 2>/dev/null
}

netns_cleanup() {
  local code=$?
  trap - EXIT INT TERM HUP
  local name
  for name in "${!NETNS_PIDS[@]}"; do
    local pid=${NETNS_PIDS[$name]}
    if kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid" 2>/dev/null
    fi
  done
  for name in "${!NETNS_PIDS[@]}"; do
    local pid=${NETNS_PIDS[$name]}
    for _ in $(seq 1 30); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null
    wait "$pid" 2>/dev/null
  done
  local ns
  for ns in "${NETNS_CREATED[@]}"; do netns_delete "$ns"; done
  [ -n "$NETNS_GUARD_PID" ] && kill "$NETNS_GUARD_PID" 2>/dev/null
  if [ -n "$RMC_SOURCE_DIR" ] && [ -x "$RMC_SOURCE_DIR/tests/dds/clean_shm.sh" ]; then
    "$RMC_SOURCE_DIR/tests/dds/clean_shm.sh" >/dev/null 2>&1
  fi
  for ns in "${NETNS_CREATED[@]}"; do
    ip netns list 2>/dev/null | awk '{print $1}' | grep -qx "$ns" && { echo "cleanup: namespace $ns still there" >&2; code=1; }
  done
  exit "$code"
}

netns_init() {
  NETNS_ID=$1
  [[ "$NETNS_ID" =~ ^[0-9]+$ ]] && [ "$NETNS_ID" -ge 1 ] && [ "$NETNS_ID" -le 254 ] ||
    netns_fail "netns_init: test id must be 1..254, got '$NETNS_ID'"
  [ "$(id -u)" = 0 ] || netns_skip "needs root (CAP_NET_ADMIN) to create network namespaces; run ctest as root"
  command -v ip >/dev/null || netns_skip "the ip command (iproute2) is not installed"
  NS_R=rmcnet-r-$NETNS_ID-$$
  NS_W=rmcnet-w-$NETNS_ID-$$
  VETH_R=rr$NETNS_ID-$$
  VETH_W=rw$NETNS_ID-$$
  ADDR_R=10.231.$NETNS_ID.1
  ADDR_W=10.231.$NETNS_ID.2
  NETNS_OUT=${NETNS_OUT:-${RMC_NETNS_OUT:-/tmp/rmc-netns}/$(basename "$0" .sh)-$NETNS_ID}
  rm -rf "$NETNS_OUT"
  mkdir -p "$NETNS_OUT"
  : >"$NETNS_OUT/marks.csv"
  netns_remove_stale
  trap netns_cleanup EXIT
  trap 'exit 130' INT TERM HUP
  local err
  if ! err=$(ip netns add "$NS_R" 2>&1); then
    netns_skip "cannot create a network namespace (ip netns add: $err)"
  fi
  NETNS_CREATED+=("$NS_R")
  ip netns add "$NS_W" || netns_fail "ip netns add $NS_W"
  NETNS_CREATED+=("$NS_W")
  # A guardian outside this shell's process tree removes the namespaces if this shell dies without its trap.
  ( setsid bash -c '
      while kill -0 '"$$"' 2>/dev/null; do sleep 0.5; done
      for ns in '"$NS_R $NS_W"'; do
        for p in $(ip netns pids $ns 2>/dev/null); do kill -9 $p 2>/dev/null; done
        sleep 0.5; ip netns del $ns 2>/dev/null
      done' >/dev/null 2>&1 </dev/null & echo $! >"$NETNS_OUT/guard.pid" )
  NETNS_GUARD_PID=$(cat "$NETNS_OUT/guard.pid")
  ip link add "$VETH_R" netns "$NS_R" type veth peer name "$VETH_W" netns "$NS_W" ||
    netns_fail "ip link add veth pair $VETH_R / $VETH_W"
  ip -n "$NS_R" addr add "$ADDR_R/24" dev "$VETH_R" || netns_fail "address $ADDR_R"
  ip -n "$NS_W" addr add "$ADDR_W/24" dev "$VETH_W" || netns_fail "address $ADDR_W"
  local ns
  for ns in "$NS_R" "$NS_W"; do
    ip -n "$ns" link set lo up || netns_fail "lo up in $ns"
    ip netns exec "$ns" sysctl -qw net.ipv6.conf.all.disable_ipv6=1 >/dev/null 2>&1
  done
  ip -n "$NS_R" link set "$VETH_R" up || netns_fail "$VETH_R up"
  ip -n "$NS_W" link set "$VETH_W" up || netns_fail "$VETH_W up"
  netns_routes
  # The link works before anything runs on it (UDP echo: the machine has no ping).
  ip netns exec "$NS_W" /usr/bin/python3 "$NETNS_HERE/udp_echo.py" serve "$ADDR_W" 7 >/dev/null 2>&1 &
  NETNS_PIDS[udp_echo]=$!
  for _ in $(seq 1 20); do
    [ "$(netns_ping 1)" = 1 ] && break
    sleep 0.1
  done
  [ "$(netns_ping 1)" = 1 ] || netns_fail "no UDP round trip $ADDR_R -> $ADDR_W over the veth"
  netns_log "robot $NS_R ($VETH_R $ADDR_R) <-> workstation $NS_W ($VETH_W $ADDR_W), output $NETNS_OUT"
}

# Multicast (DDS discovery) goes out of the veth; a default route makes the namespace look like a host.
# Routes of a device go away when it goes down: netns_link_up adds them again.
netns_routes() {
  ip -n "$NS_R" route replace 224.0.0.0/4 dev "$VETH_R" 2>/dev/null
  ip -n "$NS_W" route replace 224.0.0.0/4 dev "$VETH_W" 2>/dev/null
  ip -n "$NS_R" route replace default via "$ADDR_W" dev "$VETH_R" 2>/dev/null
  ip -n "$NS_W" route replace default via "$ADDR_R" dev "$VETH_W" 2>/dev/null
}

# netns_ping COUNT [GAP_S] [WAIT_S]: UDP round trips robot -> workstation echo; prints how many came back.
netns_ping() {
  ip netns exec "$NS_R" /usr/bin/python3 "$NETNS_HERE/udp_echo.py" ping "$ADDR_W" 7 "$1" "${2:-0.002}" "${3:-0.3}" 2>/dev/null || echo 0
}

netns_ns() {
  case $1 in
    robot) echo "$NS_R" ;;
    ws | workstation) echo "$NS_W" ;;
    *) netns_fail "unknown namespace '$1' (robot or ws)" ;;
  esac
}

netns_bg() {
  local name=$1 where side=$2
  where=$(netns_ns "$2")
  shift 2
  ip netns exec "$where" "$@" >"$NETNS_OUT/$name.log" 2>&1 &
  NETNS_PIDS[$name]=$!
  netns_log "started $name (pid $!) in $side: $*"
}

# netns_realtime_priority: sets the arrays rt (prefix for the loop's processes: SCHED_FIFO 30) and nonrt (prefix
# for the monitor: normal priority), and raises this shell to SCHED_FIFO 40. RMC_NETNS_RT=0, or no permission
# for SCHED_FIFO, leaves both empty.
netns_realtime_priority() {
  rt=()
  nonrt=()
  if [ "${RMC_NETNS_RT:-1}" != 0 ] && chrt -f 30 true 2>/dev/null; then
    rt=(chrt -f 30)
    nonrt=(chrt -o 0)
    # This shell times the fault phases and runs ip/nft: above the loop (it sleeps nearly always), or a busy
    # loop (Fast DDS under 20 % loss) stretched a 6 s phase to 14 s. The monitor runs at normal priority.
    chrt -f -p 40 $$
  fi
}

netns_alive() { kill -0 "${NETNS_PIDS[$1]}" 2>/dev/null; }

netns_wait() {
  local name=$1 timeout=${2:-120} pid=${NETNS_PIDS[$1]} waited=0
  while kill -0 "$pid" 2>/dev/null; do
    if [ "$waited" -ge $((timeout * 10)) ]; then
      netns_log "$name did not exit within $timeout s"
      return 124
    fi
    sleep 0.1
    waited=$((waited + 1))
  done
  wait "$pid"
  local code=$?
  netns_log "$name exited with $code"
  return $code
}

netns_kill() {
  local name=$1 sig=${2:-KILL} pid=${NETNS_PIDS[$1]}
  kill "-$sig" "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  local code=$?
  netns_log "$name (pid $pid) got SIG$sig, exit status $code"
  return 0
}

netns_loss() {
  local p=$1
  ip netns exec "$NS_R" nft delete table inet rmc_loss 2>/dev/null
  if [ "$p" -gt 0 ]; then
    local match="numgen random mod 100 < $p"
    [ "$p" -ge 100 ] && match=""
    command -v nft >/dev/null || netns_fail "nft (nftables) is not installed"
    ip netns exec "$NS_R" nft -f - <<EOF || netns_fail "nft rules for $p % loss"
table inet rmc_loss {
  chain in { type filter hook input priority 0; policy accept; iifname "$VETH_R" $match counter drop; }
  chain out { type filter hook output priority 0; policy accept; oifname "$VETH_R" $match counter drop; }
}
EOF
  fi
  netns_mark "loss_$p"
}

# Packets the loss rules dropped so far (both directions), from the nft counters.
netns_loss_dropped() {
  ip netns exec "$NS_R" nft list table inet rmc_loss 2>/dev/null | grep -o 'packets [0-9]*' | awk '{s += $2} END {print s + 0}'
}

# UDP counters of both namespaces (receive-buffer drops show why a reliable sample needed a repair).
netns_udp_counters() {
  local ns
  for ns in "$NS_R" "$NS_W"; do
    printf '%s: ' "$ns"
    ip netns exec "$ns" nstat -az 2>/dev/null | awk '/^Udp(InDatagrams|RcvbufErrors|InErrors|SndbufErrors|OutDatagrams) /{printf "%s %s  ", $1, $2}'
    echo
  done
}

# (marked just before the command: times measured from the mark are upper bounds)
netns_link_down() { netns_mark link_down; ip -n "$NS_R" link set "$VETH_R" down || netns_fail "link down"; }
netns_link_up() {
  netns_mark link_up
  ip -n "$NS_R" link set "$VETH_R" up || netns_fail "link up"
  netns_routes
}
netns_multicast_off() {
  ip -n "$NS_R" link set dev "$VETH_R" multicast off || netns_fail "multicast off $VETH_R"
  ip -n "$NS_W" link set dev "$VETH_W" multicast off || netns_fail "multicast off $VETH_W"
  netns_log "multicast off on $VETH_R and $VETH_W"
}
