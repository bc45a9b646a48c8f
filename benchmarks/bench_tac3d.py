"""Tac3D receiver: decode + reassembly throughput on one core, and loss over loopback.

Usage: python benchmarks/bench_tac3d.py [--frames 5000] [--seconds 60]
- throughput: pre-encoded 400-marker frames with the five usual fields, fed to the reassembler;
- loss: two senders at 100 Hz each into one receiver on 127.0.0.1 for --seconds, counting every
  frame that did not arrive complete.
"""
import argparse
import socket
import threading
import time

import numpy as np

from tacframe_tac3d import wire
from tacframe_tac3d.receiver import Reassembler, Receiver
from tacframe_tac3d.sender import Sender

import machine


def throughput(n):
    rng = np.random.default_rng(0)
    fields = {k: rng.normal(size=(400, 3)) for k in ("3D_Positions", "3D_Displacements", "3D_Forces")}
    fields["3D_ResultantForce"] = rng.normal(size=(1, 3))
    fields["3D_ResultantMoment"] = rng.normal(size=(1, 3))
    frames = [wire.encode_frame("AD2-0065L", i, i / 30, fields, i) for i in range(n)]
    r = Reassembler()
    src = ("127.0.0.1", 5)
    t0 = time.perf_counter()
    done = sum(1 for grams in frames for g in grams if r.feed(g, src, 0.0) is not None)
    wall = time.perf_counter() - t0
    return done / wall, len(frames[0])


def loss(seconds):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    rx = Receiver("127.0.0.1", port)
    rx.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    sent = {}

    def send(sn):
        tx = Sender(("127.0.0.1", port), sn)
        sent[sn] = tx.run("shear", 100.0, seconds)
        tx.close()
    threads = [threading.Thread(target=send, args=(sn,)) for sn in ("L-1", "R-1")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    time.sleep(0.3)
    stats = rx.stats()
    rx.close()
    return sent, stats


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=5000)
    ap.add_argument("--seconds", type=float, default=60.0)
    args = ap.parse_args()
    machine.start()
    rate, grams = throughput(args.frames)
    print(f"decode + reassembly, 400 markers x 5 fields ({grams} datagrams a frame): "
          f"{rate:.0f} frames/s on one core")
    machine.release_cores()
    sent, stats = loss(args.seconds)
    total = sum(sent.values())
    lost = total - stats["frames_completed"]
    print(f"loopback, 2 senders x 100 Hz x {args.seconds:.0f} s: {total} frames sent, "
          f"{stats['frames_completed']} completed, {lost} lost; counters {stats}")


if __name__ == "__main__":
    main()
