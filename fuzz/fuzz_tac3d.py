"""A longer fuzz run of the Tac3D datagram parser and reassembler.

Usage: python fuzz/fuzz_tac3d.py [--count 100000] [--seed 0]
Mutates real frames (byte flips, truncations, duplicated and reordered datagrams, random headers,
random bytes) and feeds them to one long-lived reassembler. Any exception is a failure.
"""
import argparse
import random
import struct
import sys
import time

import numpy as np

from tacframe_tac3d import wire
from tacframe_tac3d.receiver import Reassembler


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=100_000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rnd = random.Random(args.seed)
    rng = np.random.default_rng(args.seed)
    base = [wire.encode_frame("F-%d" % k, k, k / 30.0,
                              {"3D_Positions": rng.normal(size=(400, 3)),
                               "3D_Displacements": rng.normal(size=(400, 3))}, k) for k in range(8)]
    r = Reassembler(max_pending=32, max_age_s=0.5)
    t0 = time.perf_counter()
    n = 0
    while n < args.count:
        grams = list(rnd.choice(base))
        op = rnd.randrange(6)
        if op == 0:
            i = rnd.randrange(len(grams))
            g = bytearray(grams[i])
            for _ in range(rnd.randint(1, 8)):
                g[rnd.randrange(len(g))] = rnd.randrange(256)
            grams[i] = bytes(g)
        elif op == 1:
            i = rnd.randrange(len(grams))
            grams[i] = grams[i][:rnd.randrange(len(grams[i]))]
        elif op == 2:
            grams += rnd.sample(grams, k=min(3, len(grams)))
            rnd.shuffle(grams)
        elif op == 3:
            grams = [struct.pack("<IHH", rnd.getrandbits(32), rnd.getrandbits(16),
                                 rnd.getrandbits(16)) + g[8:] for g in grams]
        elif op == 4:
            grams = [bytes(rnd.getrandbits(8) for _ in range(rnd.randrange(40)))]
        for g in grams:
            try:
                r.feed(g, ("127.0.0.1", rnd.randrange(4)), n * 1e-4)
            except Exception as exc:
                print(f"FAIL after {n} datagrams: {type(exc).__name__}: {exc}", file=sys.stderr)
                return 1
            n += 1
    s = r.stats()
    print(f"{n} mutated datagrams in {time.perf_counter() - t0:.1f} s, no exception; "
          f"{s['frames_completed']} frames completed, malformed by reason {s['dropped_malformed']}, "
          f"{s['dropped_incomplete']} incomplete dropped, {s['pending']} pending at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
