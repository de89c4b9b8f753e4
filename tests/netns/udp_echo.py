#!/usr/bin/python3
"""UDP round trips between the namespaces (the machine has no ping).
  udp_echo.py serve ADDR PORT            echo every datagram back (until killed)
  udp_echo.py ping ADDR PORT COUNT [GAP_S] [WAIT_S]   send COUNT datagrams, print how many came back
"""
import socket
import sys
import time

if sys.argv[1] == "serve":
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((sys.argv[2], int(sys.argv[3])))
    while True:
        data, peer = s.recvfrom(2048)
        s.sendto(data, peer)
else:
    addr, port, count = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    gap = float(sys.argv[5]) if len(sys.argv) > 5 else 0.002
    wait = float(sys.argv[6]) if len(sys.argv) > 6 else 0.5
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setblocking(False)
    got = set()
    def drain():
        while True:
            try:
                data, _ = s.recvfrom(2048)
                got.add(data)
            except BlockingIOError:
                return
    for i in range(count):
        try:
            s.sendto(str(i).encode(), (addr, port))
        except OSError:
            pass   # network unreachable while the link is down: a lost round trip
        drain()
        time.sleep(gap)
    end = time.monotonic() + wait
    while time.monotonic() < end and len(got) < count:
        drain()
        time.sleep(0.005)
    print(len(got))
