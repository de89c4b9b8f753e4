#!/bin/bash
# The harness itself: two namespaces joined by a veth pair with their own addresses; a command runs in each;
# 100 % loss and link down cut the link and it comes back; everything is removed afterwards, also when the
# test shell is killed with SIGKILL (its guardian) or exits on an error (trap).
# usage: harness_test.sh ID
set -u
here=$(cd "$(dirname "$0")" && pwd)
source "$here/netns_lib.sh"
id=$1

child() {   # a harness run in a child shell; prints its namespace names, then does $1
  NETNS_OUT=$NETNS_OUT/child-$2 bash -c 'source "'"$here"'/netns_lib.sh"; netns_init '"$2"' 2>/dev/null
    echo "$NS_R $NS_W"; '"$1"
}

netns_init "$id"
ping_w() { [ "$(netns_ping 1)" = 1 ]; }
ping_w || netns_fail "robot cannot reach the workstation over the veth"
[ "$(ip netns exec "$NS_R" ip -4 -o addr show dev "$VETH_R" | awk '{print $4}')" = "$ADDR_R/24" ] ||
  netns_fail "robot veth address is not $ADDR_R/24"
# the namespaces are isolated from the host: the host has no such address
ip -4 -o addr | grep -q " $ADDR_R/" && netns_fail "$ADDR_R is visible on the host"
# commands run in each namespace
netns_bg w ws sh -c 'ip -4 -o addr show; sleep 0.2'
netns_wait w 10 || netns_fail "command in the workstation namespace failed"
grep -q "$ADDR_W/24" "$NETNS_OUT/w.log" || netns_fail "the workstation command did not run in its namespace"
# 100 % loss cuts the link, removing the rules restores it
netns_loss 100
ping_w && netns_fail "ping passed with 100 % loss"
[ "$(netns_loss_dropped)" -ge 1 ] || netns_fail "the loss rules dropped nothing"
netns_loss 0
ping_w || netns_fail "no ping after the loss rules were removed"
# 30 % loss drops some, not all (statistical: 200 pings)
netns_loss 30
back=$(netns_ping 400)
loss=$(( (400 - back) * 100 / 400 ))
netns_loss 0
awk -v l="$loss" 'BEGIN { exit !(l > 25 && l < 75) }' ||
  netns_fail "30 % per direction should lose ~51 % of the round trips, lost $loss %"
echo "30 % loss per direction: $loss % of the pings lost (expected about 51 %)"
# link down / up
netns_link_down
ping_w && netns_fail "ping passed with the link down"
netns_link_up
for _ in $(seq 1 30); do ping_w && break; sleep 0.1; done
ping_w || netns_fail "no ping after link up"
ip -n "$NS_R" route | grep -q '^default' || netns_fail "default route not restored after link up"

# cleanup: a failing run (exit 1) and a run killed with SIGKILL leave nothing behind
names=$(child 'exit 3' $((id + 1)))
code=$?
[ "$code" = 3 ] || netns_fail "child exit code $code, expected 3"
for ns in $names; do ip netns list 2>/dev/null | grep -qw "$ns" && netns_fail "namespace $ns left after a failing run"; done
NETNS_OUT=$NETNS_OUT/child-k bash -c 'source "'"$here"'/netns_lib.sh"; netns_init '"$((id + 2))"' 2>/dev/null
  echo "$NS_R $NS_W" >"'"$NETNS_OUT"'/killed.names"; exec sleep 60' >/dev/null 2>&1 &
killed=$!
for _ in $(seq 1 50); do [ -s "$NETNS_OUT/killed.names" ] && break; sleep 0.1; done
[ -s "$NETNS_OUT/killed.names" ] || netns_fail "the child run did not start"
names=$(cat "$NETNS_OUT/killed.names")
for ns in $names; do ip netns list 2>/dev/null | grep -qw "$ns" || netns_fail "namespace $ns missing while its run is alive"; done
kill -9 $killed
wait $killed 2>/dev/null
left=1
for _ in $(seq 1 50); do
  left=0
  for ns in $names; do ip netns list 2>/dev/null | grep -qw "$ns" && left=1; done
  [ $left = 0 ] && break
  sleep 0.1
done
[ $left = 0 ] || netns_fail "namespaces $names left after SIGKILL of their run"
echo "harness: namespaces, veth, loss, link down/up and cleanup (exit, SIGKILL) work"
