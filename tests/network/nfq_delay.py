#!/usr/bin/env python3
"""A fixed delay for every packet of an NFQUEUE queue, without netem (this kernel has none).

  nfq_delay.py --queue N --delay-ms MS

iptables (`-j NFQUEUE --queue-num N`) hands each matching packet to this program over
nfnetlink_queue; it issues the packet's ACCEPT verdict MS milliseconds after the packet
arrived, in arrival order, so every packet is held for that long in the kernel. Standard
library only: the netlink messages are packed by hand (linux/netfilter/nfnetlink_queue.h).
"""
import argparse
import collections
import select
import socket
import struct
import sys
import time

NETLINK_NETFILTER = 12
NFNL_SUBSYS_QUEUE = 3
NFQNL_MSG_PACKET, NFQNL_MSG_VERDICT, NFQNL_MSG_CONFIG = 0, 1, 2
NFQA_CFG_CMD, NFQA_CFG_PARAMS = 1, 2
NFQA_PACKET_HDR, NFQA_VERDICT_HDR = 1, 2
NFQNL_CFG_CMD_BIND = 1
NFQNL_COPY_META = 1
NLM_F_REQUEST, NLM_F_ACK = 1, 4
NLMSG_ERROR = 2
NF_ACCEPT = 1


def attr(kind, payload):
    length = 4 + len(payload)
    return struct.pack("=HH", length, kind) + payload + b"\0" * ((4 - length % 4) % 4)


def message(msg_type, queue, attrs, flags=NLM_F_REQUEST, seq=0):
    body = struct.pack("=BBH", socket.AF_UNSPEC, 0, socket.htons(queue)) + b"".join(attrs)
    return struct.pack("=IHHII", 16 + len(body), (NFNL_SUBSYS_QUEUE << 8) | msg_type, flags, seq, 0) + body


def request(sock, msg):
    sock.send(msg)
    reply = sock.recv(65536)
    length, kind = struct.unpack_from("=IH", reply)
    if kind == NLMSG_ERROR:
        (err,) = struct.unpack_from("=i", reply, 16)
        if err != 0:
            raise OSError(-err, "nfnetlink_queue configuration refused")


def packet_ids(data):
    """The packet ids of every NFQNL_MSG_PACKET in one netlink datagram."""
    ids = []
    offset = 0
    while offset + 16 <= len(data):
        length, kind = struct.unpack_from("=IH", data, offset)
        if length < 16:
            break
        if kind == (NFNL_SUBSYS_QUEUE << 8) | NFQNL_MSG_PACKET:
            a = offset + 20  # nlmsghdr (16) + nfgenmsg (4)
            while a + 4 <= offset + length:
                alen, akind = struct.unpack_from("=HH", data, a)
                if alen < 4:
                    break
                if (akind & 0x7FFF) == NFQA_PACKET_HDR:
                    ids.append(struct.unpack_from("!I", data, a + 4)[0])
                a += (alen + 3) & ~3
        offset += (length + 3) & ~3
    return ids


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--queue", type=int, required=True)
    p.add_argument("--delay-ms", type=float, required=True)
    a = p.parse_args()
    delay_ns = int(a.delay_ms * 1e6)
    sock = socket.socket(socket.AF_NETLINK, socket.SOCK_RAW, NETLINK_NETFILTER)
    sock.bind((0, 0))
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    request(sock, message(NFQNL_MSG_CONFIG, a.queue, [attr(NFQA_CFG_CMD, struct.pack("!BBH", NFQNL_CFG_CMD_BIND, 0, 0))],
                          NLM_F_REQUEST | NLM_F_ACK, 1))
    request(sock, message(NFQNL_MSG_CONFIG, a.queue, [attr(NFQA_CFG_PARAMS, struct.pack("!IB", 0, NFQNL_COPY_META))],
                          NLM_F_REQUEST | NLM_F_ACK, 2))
    print(f"nfq_delay: queue {a.queue}, every packet held {a.delay_ms:.0f} ms", flush=True)
    held = collections.deque()  # (due_ns, packet id), in arrival order
    released = 0
    while True:
        timeout = None
        if held:
            timeout = max(0.0, (held[0][0] - time.monotonic_ns()) * 1e-9)
        ready, _, _ = select.select([sock], [], [], timeout)
        if ready:
            now = time.monotonic_ns()
            for pid in packet_ids(sock.recv(1 << 16)):
                held.append((now + delay_ns, pid))
        now = time.monotonic_ns()
        while held and held[0][0] <= now:
            _, pid = held.popleft()
            sock.send(message(NFQNL_MSG_VERDICT, a.queue, [attr(NFQA_VERDICT_HDR, struct.pack("!II", NF_ACCEPT, pid))]))
            released += 1


if __name__ == "__main__":
    try:
        main()
    except KeyboardInterrupt:
        sys.exit(0)
