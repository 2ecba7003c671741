#!/usr/bin/env python3
"""Independent implementation of study::assign (docs/study.md, "Trials and assignment"), for the
golden values hardcoded in tests/study/assign_test.cpp. Run: python3 tests/study/golden_assign.py
"""
M = (1 << 64) - 1
GAMMA = 0x9E3779B97F4A7C15


def mix64(z):
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
    return z ^ (z >> 31)


class SplitMix64:
    def __init__(self, seed):
        self.state = seed & M

    def next(self):
        self.state = (self.state + GAMMA) & M
        return mix64(self.state)


def rotl(x, k):
    return ((x << k) | (x >> (64 - k))) & M


class Xoshiro256ss:
    def __init__(self, seed):
        sm = SplitMix64(seed)
        self.s = [sm.next() for _ in range(4)]

    def next(self):
        s = self.s
        result = (rotl((s[1] * 5) & M, 7) * 9) & M
        t = (s[1] << 17) & M
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        return result

    def bounded(self, n):
        threshold = (1 << 64) % n
        while True:
            x = self.next()
            if x >= threshold:
                return x % n


def assign(seed, conditions, dances, trials, p):
    rng = Xoshiro256ss(seed ^ mix64(p))
    out = []
    r = 0
    while len(out) < trials:
        order = list(range(dances))
        for i in range(dances - 1, 0, -1):
            j = rng.bounded(i + 1)
            order[i], order[j] = order[j], order[i]
        for i in order:
            if len(out) == trials:
                break
            a = (p + i + r) % 2
            out.append((i, conditions[a]))
        r += 1
    return out


if __name__ == "__main__":
    sm = SplitMix64(0)
    print("splitmix64(0):", ", ".join(hex(sm.next()) for _ in range(3)))
    x = Xoshiro256ss(42)
    print("xoshiro256**(42):", ", ".join(hex(x.next()) for _ in range(4)))
    x = Xoshiro256ss(42)
    print("bounded(42) n=7:", [x.bounded(7) for _ in range(10)])
    for p in range(3):
        print("seed 20101 p", p, "5 dances, 7 trials:", assign(20101, ["keypose", "uniform"], 5, 7, p))
    print("seed 2^64-1 p 12345, 3 dances:", assign(M, ["keypose", "uniform"], 3, 3, 12345))
