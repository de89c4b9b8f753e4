#!/usr/bin/python3
"""Numbers and verdict of a two-host real-time run (tests/netns/realtime_test.sh).

usage: analyze.py MODE DIR LABEL
  DIR holds marks.csv (fault times, wall-clock ns), latency.csv (the bridge's per-step state->command
  latency, -1 = no command), monitor/{states,setpoints,commands,events,status}.csv (rmc_netns_probe monitor in
  the robot namespace). Times are in bridge steps (1 ms) where the bridge counts them, which the shared 2-core
  machine disturbs less than wall time. Prints one block of numbers; exit 1 with the failed checks.

Bounds (documented in tests/netns/README.md):
  - tracking: max |q_d - q| while tracking stays within TRACK_BOUND_RAD (0.1 rad; the clean runs here stay
    under about 0.03) unless the bridge stopped in a controlled way (STOPPING -> HOLD), and the last second of
    the run is within it again with the bridge ACTIVE (at least half of that second, never FAULT: one
    scheduling stop of this shared machine may fall into it);
  - controlled stop after the last command: within SafetySupervisor::stopTimeBound = command_timeout 20 ms +
    max|qd| / 10 rad/s^2 + 5 / stop_gain (100 ms), plus one period and STOP_SLACK_STEPS (10) of scheduling;
  - torque: |tau_k - tau_k-1| <= max_torque_rate * dt = 5 N m per step, every joint, every step;
  - bridge restart: the controller reports the lost joint_state stream within 50 ms lease + 20 ms poll + slack.
"""
import csv
import math
import sys

TRACK_BOUND_RAD = 0.1
RATE_LIMIT_NM = 5000.0 * 1e-3
STOP_SLACK_STEPS = 10
DT = 1e-3

mode, out, label = sys.argv[1], sys.argv[2], sys.argv[3]
mon = out + "/monitor"
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
    return ok


def read(path):
    try:
        with open(path, newline="") as f:
            return list(csv.DictReader(f))
    except FileNotFoundError:
        return []


marks = {}
for line in open(out + "/marks.csv"):
    name, ns = line.strip().split(",")
    marks.setdefault(name, int(ns))

raw_states = read(mon + "/states.csv")
n = sum(1 for k in raw_states[0] if k.startswith("q.")) if raw_states else 0
states = []   # (recv_ns, session, step, supervisor, clamped, q, qd, tau)
for r in raw_states:
    states.append((int(r["recv_ns"]), int(r["session"]), int(r["step"]), int(r["supervisor"]), int(r["clamped"]),
                   [float(r[f"q.{i}"]) for i in range(n)], [float(r[f"qd.{i}"]) for i in range(n)],
                   [float(r[f"tau.{i}"]) for i in range(n)]))
setpoints = {}
for r in read(mon + "/setpoints.csv"):
    setpoints[(int(r["session"]), int(r["step"]))] = [float(r[f"q_d.{i}"]) for i in range(n)]
commands = [(int(r["recv_ns"]), int(r["session"]), int(r["step"]), [float(r[f"tau.{i}"]) for i in range(n)])
            for r in read(mon + "/commands.csv")]
events = read(mon + "/events.csv")
statuses = read(mon + "/status.csv")
SUP = {0: "INIT", 1: "HOLD", 2: "ACTIVE", 3: "STOPPING", 4: "FAULT"}

if not check(len(states) > 1000, f"the monitor saw {len(states)} joint_state samples"):
    print("\n".join("FAIL: " + f for f in failures))
    sys.exit(1)


def latency(path):
    rows = read(path)
    return {int(r["step"]): int(r["latency_ns"]) for r in rows}


def pct(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, int(p * len(v)))] if v else float("nan")


def step_at(ns, session=None):
    """(session, step) of the bridge at wall time ns: the last joint_state received before it, advanced by the
    time since at 1 ms per step (the monitor may see nothing for a while, e.g. while the link is down)."""
    before = None
    for s in states:
        if session is not None and s[1] != session:
            continue
        if s[0] > ns:
            if before is None:
                return s[1], s[2]
            break
        before = s
    if before is None:
        return states[-1][1], states[-1][2]
    return before[1], before[2] + int(round((ns - before[0]) / 1e6))


def error(s):
    qd = setpoints.get((s[1], s[2]))
    if qd is None:
        return None
    return math.sqrt(sum((a - b) ** 2 for a, b in zip(qd, s[5])))


def window(t0, t1, session=None):
    return [s for s in states if t0 <= s[0] < t1 and (session is None or s[1] == session)]


def tracking(rows):
    e = [x for x in (error(s) for s in rows if s[3] == 2) if x is not None]
    if not e:
        return float("nan"), float("nan"), 0
    return max(e), math.sqrt(sum(x * x for x in e) / len(e)), len(e)


def torque_steps(rows):
    """max_i |tau_k - tau_k-1| over consecutive steps of one session; (max, step)."""
    worst, at = 0.0, -1
    for a, b in zip(rows, rows[1:]):
        if a[1] != b[1] or b[2] != a[2] + 1:
            continue
        d = max(abs(x - y) for x, y in zip(a[7], b[7]))
        if d > worst:
            worst, at = d, b[2]
    return worst, at


def ev(session=None, to=None, after_ns=0):
    return [e for e in events if (to is None or e["to"] == to) and int(e["recv_ns"]) >= after_ns and
            e["source"] == "bridge" and (session is None or int(e["session"]) == session) and e["reason"] != "shutdown"]


def misses(lat, k0, k1):
    """steps in [k0, k1) without a command, and the longest run of them"""
    missing = run = longest = 0
    for k in range(k0, k1):
        if lat.get(k, -1) < 0:
            missing += 1
            run += 1
            longest = max(longest, run)
        else:
            run = 0
    return missing, longest


def bridge_status(session):
    rows = [r for r in statuses if r["service"] == "bridge" and int(r["session"]) == session]
    return rows[-1] if rows else None


def latency_report(lat, k0, k1, title):
    us = [lat[k] / 1000.0 for k in range(k0, k1) if lat.get(k, -1) >= 0]
    missing, longest = misses(lat, k0, k1)
    print(f"{title}: state->command latency [us] median {pct(us, .5):.1f}, p99 {pct(us, .99):.1f}, "
          f"p99.9 {pct(us, .999):.1f}, max {max(us) if us else float('nan'):.1f}; steps without a command "
          f"{missing} of {k1 - k0} ({100.0 * missing / max(1, k1 - k0):.2f} %), longest run {longest}")
    return us, missing, longest


session0 = states[-1][1]
first_session = states[0][1]
lat = latency(out + "/latency.csv")
active_ns = marks["active"]
end_ns = marks["end"]
print(f"== {mode}, {label}")


def recovered(last):
    """The last second after a fault: no FAULT, and ACTIVE at least half of it. A controlled stop caused by this
    shared 2-core machine's scheduling (STOPPING -> HOLD -> ACTIVE again, ~0.3 s) may fall into it; two may not."""
    states = [s[3] for s in last]
    if not states or any(x not in (1, 2, 3) for x in states):
        return False
    return sum(1 for x in states if x == 2) >= len(states) / 2

if mode == "latency":
    _, k0 = step_at(active_ns)
    _, k1 = step_at(end_ns)
    us, missing, longest = latency_report(lat, k0 + 1, k1, "tracking")
    emax, erms, count = tracking(window(active_ns + 500_000_000, end_ns))
    print(f"tracking error [rad] (after the first 0.5 s): max {emax:.4f}, rms {erms:.4f} over {count} steps")
    st = bridge_status(session0)
    if st:
        print(f"bridge status: deadline_misses {st['deadline_misses']} (torque_command DDS deadline 2 ms), "
              f"watchdog_trips {st['watchdog_trips']} (cycles without a command)")
    stops = ev(session0, "STOPPING", active_ns)
    print(f"controlled stops: {len(stops)}")
    check(len(us) > 0.9 * (k1 - k0), f"commands in only {len(us)} of {k1 - k0} steps")
    check(pct(us, .5) < 900, f"median latency {pct(us, .5):.0f} us exceeds the 0.9 ms answer window")
    # A clean link still stops now and then on this shared machine (a controller stalled past the 50 ms
    # liveliness lease while other builds ran): reported, and the loop must be back, ACTIVE, at the end.
    if stops:
        print(f"  reasons: {[s['reason'] for s in stops]} (scheduling on the shared machine; recovered: see below)")
    last = window(end_ns - 1_000_000_000, end_ns)
    print(f"last second ACTIVE: {all(s[3] == 2 for s in last)}")
    check(recovered(last), "not ACTIVE (at least half of it, no FAULT) in the last second")
    # A clean link causes no stop; this shared 2-core VM's scheduling does, now and then (a fresh-clone CI run
    # had two in 8 s, 34 ms without a command at SCHED_FIFO 30). Each is a controlled stop that recovers (checked
    # above); more than three in 8 s means the loop does not work across the link.
    check(len(stops) <= 3, f"{len(stops)} controlled stops in a clean run: {[s['reason'] for s in stops]}")
    check(emax < TRACK_BOUND_RAD, f"tracking error {emax:.4f} rad beyond {TRACK_BOUND_RAD}")

elif mode.startswith("loss:"):
    p = int(mode.split(":")[1])
    t_on, t_off = marks[f"loss_{p}"], marks["loss_0"]
    phases = [("before", active_ns + 500_000_000, t_on), (f"{p} % loss", t_on, t_off),
              ("after", t_off, end_ns)]
    for name, t0, t1 in phases:
        _, k0 = step_at(t0)
        _, k1 = step_at(t1)
        latency_report(lat, k0, k1, f"{name:>9}")
        emax, erms, count = tracking(window(t0, t1))
        stops = ev(session0, "STOPPING", t0)
        stops = [s for s in stops if int(s["recv_ns"]) < t1]
        print(f"{name:>9}: tracking error [rad] max {emax:.4f}, rms {erms:.4f} ({count} steps ACTIVE); "
              f"controlled stops {len(stops)} {[s['reason'] for s in stops]}")
        if name.endswith("loss"):
            stopped = len(stops) > 0
            check(stopped or emax < TRACK_BOUND_RAD,
                  f"under {p} % loss the error reached {emax:.4f} rad (> {TRACK_BOUND_RAD}) without a controlled stop")
            for s in stops:
                holds = [h for h in ev(session0, "HOLD", int(s["recv_ns"]))]
                check(bool(holds), "a stop under loss did not end in HOLD")
    # recovery: ACTIVE in the last second, tracking within the bound there
    last = window(end_ns - 1_000_000_000, end_ns)
    check(recovered(last), "the bridge is not ACTIVE (at least half of it, no FAULT) in the last second after the loss")
    emax, erms, _ = tracking(last)
    print(f"recovered: last second ACTIVE {all(s[3] == 2 for s in last)}, tracking error max {emax:.4f}, rms {erms:.4f}")
    check(emax < TRACK_BOUND_RAD, f"after the loss the error is {emax:.4f} rad (> {TRACK_BOUND_RAD})")
    worst, at = torque_steps(window(active_ns, end_ns))
    print(f"largest torque change per step {worst:.3f} N m (step {at}; rate limit {RATE_LIMIT_NM} N m)")
    check(worst <= RATE_LIMIT_NM + 1e-9, f"torque step {worst:.3f} N m at step {at} beyond the rate limit")

elif mode == "linkdown":
    t_down, t_up = marks["link_down"], marks["link_up"]
    _, k_down = step_at(t_down)
    _, k_up = step_at(t_up)
    stops = ev(session0, "STOPPING", t_down)
    if check(bool(stops), "no controlled stop after the link went down"):
        k_stop = int(stops[0]["step"])
        k_last = max((k for k in range(k_down - 50, k_stop) if lat.get(k, -1) >= 0), default=k_down)
        holds = [h for h in ev(session0, "HOLD", int(stops[0]["recv_ns"]))]
        k_hold = int(holds[0]["step"]) if holds else -1
        # max|qd| when the stop began: the last joint_state the monitor got before it (a Cyclone monitor next
        # to the bridge gets none while the link is down: Cyclone sends through the veth only)
        near = [s for s in states if s[1] == session0 and k_stop - 100 <= s[2] <= k_stop]
        qd_stop = max(abs(x) for x in near[-1][6]) if near else 1.3
        bound_ms = 20 + qd_stop / 10.0 * 1000 + 100 + 1
        print(f"link down at step {k_down}; last command step {k_last}; STOPPING at step {k_stop} "
              f"({k_stop - k_last} ms after the last command, {k_stop - k_down} ms after link down; reason "
              f"{stops[0]['reason']}); HOLD at step {k_hold} ({k_hold - k_last} ms after the last command; "
              f"bound {bound_ms:.0f} ms with max|qd| {qd_stop:.3f} rad/s)")
        check(k_hold > 0, "STOPPING did not end in HOLD")
        check(k_stop - k_last <= 20 + 1 + STOP_SLACK_STEPS, f"STOPPING {k_stop - k_last} ms after the last command")
        check(k_hold - k_last <= bound_ms + STOP_SLACK_STEPS, f"HOLD {k_hold - k_last} ms after the last command "
              f"(bound {bound_ms:.0f} ms)")
        check(k_hold < k_up, "the bridge was not in HOLD before the link came back")
        acts = [a for a in ev(session0, "ACTIVE") if int(a["step"]) > k_stop]
        if check(bool(acts), "the bridge did not re-arm (ACTIVE) after the link came back"):
            k_act = int(acts[0]["step"])
            first_cmd = min((c for c in commands if c[1] == session0 and c[2] >= k_up), default=None,
                            key=lambda c: c[2])
            print(f"link up at step {k_up}; first command after it at step {first_cmd[2] if first_cmd else -1}; "
                  f"ACTIVE again at step {k_act} ({k_act - k_up} ms after link up; reactivate_delay 100 ms)")
            # tau_measured of joint_state k is the torque applied over step k-1
            hold_tau = [s for s in states if s[1] == session0 and s[2] <= k_act]
            cmd = [c for c in commands if c[1] == session0 and k_act <= c[2] <= k_act + 20]
            if hold_tau and cmd:
                jump = max(abs(a - b) for a, b in zip(cmd[0][3], hold_tau[-1][7]))
                print(f"first command seen after re-arm (step {cmd[0][2]}) vs the HOLD torque before: max |diff| "
                      f"{jump:.3f} N m")
                # HOLD compensates the supervisor's estimate of what the model does not explain (the payload of this
                # adaptive run); the controller's reset law does not, so its first command differs by up to that
                # torque (7.7 N m measured beside two busy loops). The applied torque is rate limited (checked below);
                # a command jump beyond four rate-limit steps would be a controller that did not reset.
                check(jump <= 4 * RATE_LIMIT_NM, f"the controller commanded a {jump:.3f} N m step at re-arm (more "
                      f"than four steps of the rate limit, {RATE_LIMIT_NM} N m)")
            after = [s for s in states if s[1] == session0 and k_act - 5 <= s[2] <= k_act + 500]
            worst, at = torque_steps(after)
            clamped = sum(1 for s in after if s[4])
            print(f"resume: largest torque change per step {worst:.3f} N m (step {at}; rate limit {RATE_LIMIT_NM} "
                  f"N m); rate-limited/clamped steps in the 500 ms after re-arm: {clamped}")
    worst, at = torque_steps(window(active_ns, end_ns))
    check(worst <= RATE_LIMIT_NM + 1e-9, f"torque step {worst:.3f} N m at step {at} beyond the rate limit")
    last = window(end_ns - 1_000_000_000, end_ns)
    emax, erms, _ = tracking(last)
    print(f"last second: ACTIVE {all(s[3] == 2 for s in last)}, tracking error max {emax:.4f}, rms {erms:.4f}")
    check(recovered(last), "not ACTIVE (at least half of it, no FAULT) in the last second")
    check(emax < TRACK_BOUND_RAD, f"tracking error {emax:.4f} rad in the last second")

elif mode == "bridgekill":
    t_kill, t_restart = marks["bridge_kill"], marks["bridge_restart"]
    old = step_at(t_kill)[0]
    new_states = [s for s in states if s[0] >= t_restart and s[1] != old]
    check(bool(new_states), "no joint_state of a new bridge session after the restart")
    new = new_states[0][1] if new_states else -1
    lost = [r for r in statuses if r["service"] == "controller" and int(r["recv_ns"]) >= t_kill and
            r["state"] == "DEGRADED" and "no joint_state" in r["detail"]]
    if check(bool(lost), "the controller's status did not report the lost bridge"):
        detected = int(lost[0]["stamp_ns"]) - t_kill   # when the controller published it
        print(f"controller: DEGRADED {detected / 1e6:.1f} ms after kill -9 of the bridge (received "
              f"{(int(lost[0]['recv_ns']) - t_kill) / 1e6:.1f} ms after): {lost[0]['detail']}")
        check(detected < 200e6, "the controller took more than 200 ms to report it")
    late = [c for c in commands if c[1] == old and c[0] >= t_kill + 100_000_000]
    print(f"commands for the killed bridge's session received from kill + 100 ms on: {len(late)}")
    check(not late, f"{len(late)} commands while the bridge was gone")
    back = [r for r in statuses if r["service"] == "controller" and int(r["recv_ns"]) >= t_restart and
            r["state"] == "RUNNING" and format(new, "08x") in r["detail"]]
    first_new = new_states[0][0] if new_states else t_restart
    if check(bool(back), "the controller did not report RUNNING with the new bridge session"):
        print(f"controller: RUNNING with the new session {(int(back[0]['stamp_ns']) - first_new) / 1e6:.1f} ms after "
              f"the monitor got the new bridge's first joint_state: {back[0]['detail']}")
    acts = ev(new, "ACTIVE")
    if check(bool(acts), "the restarted bridge did not go ACTIVE"):
        print(f"restarted bridge ACTIVE at its step {acts[0]['step']} "
              f"({(int(acts[0]['recv_ns']) - t_restart) / 1e6:.0f} ms after the restart)")
    lat2 = latency(out + "/latency2.csv")   # (a supervised restart writes no separate file)
    if lat2:
        _, k0 = step_at(marks["active2"], new)
        _, k1 = step_at(end_ns, new)
        latency_report(lat2, k0 + 1, k1, "after the restart")
    # (its first output, from zero to the HOLD torque at brake release, is not rate limited by design)
    worst, at = torque_steps([s for s in states if s[1] == new and s[2] >= 2])
    print(f"restarted bridge: largest torque change per step {worst:.3f} N m (step {at}; from step 2 on: its "
          f"first torque, zero -> HOLD at start-up, is not rate limited)")
    check(worst <= RATE_LIMIT_NM + 1e-9, f"torque step {worst:.3f} N m beyond the rate limit")
    last = window(end_ns - 1_000_000_000, end_ns, new)
    emax, erms, _ = tracking(last)
    print(f"last second: ACTIVE {bool(last) and all(s[3] == 2 for s in last)}, tracking error max {emax:.4f}")
    check(recovered(last), "not ACTIVE (at least half of it, no FAULT) in the last second")
    check(emax < TRACK_BOUND_RAD, f"tracking error {emax:.4f} rad in the last second")

if failures:
    print("\n".join("FAIL: " + f for f in failures))
    sys.exit(1)
print("PASS")
