#!/usr/bin/env python3
"""Independent facts of the shared C3D files, for tests/io/c3d_test.cpp.

Written from the C3D manual (c3d.org, "The C3D File Format User Guide") with nothing but the
struct module: it shares no code with src/io/c3d.cpp. It decodes each file the plain way (header
words, the parameter records in order, the data frames) and prints, per file: frames, rate,
point count, markers kept (model outputs listed in POINT:ANGLES/FORCES/MOMENTS/POWERS/SCALARS
dropped), the first kept label as stored, and the missing samples per kept marker, counted as

  * a residual word that is negative as a signed 16-bit word (int16 storage), or a float
    residual that is negative, NaN or >= 32768 (the word 0x8000 set: Qualisys writes 65535.0);
  * or any coordinate NaN / infinite;
  * except in a file where no sample at all has a valid residual (the writer left the word
    unused): there only non-finite or exactly (0, 0, 0) samples are missing.

Frames: the data section's complete frames, capped by the header's last - first + 1.
Usage: c3d_facts.py [DIR]   (default ../shared/data/motion/c3d beside the project root)
"""
import math
import os
import struct
import sys

MODEL_OUTPUT_GROUPS = ("ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS")


def vax_f(b):
    """DEC VAX F-floating: two little-endian words, sign/exponent/high fraction first."""
    bits = ((b[0] | b[1] << 8) << 16) | (b[2] | b[3] << 8)
    sign, exponent, fraction = bits >> 31, (bits >> 23) & 0xFF, bits & 0x7FFFFF
    if exponent == 0:
        return float("nan") if sign else 0.0
    value = (0.5 + fraction / 2.0**24) * 2.0**(exponent - 128)
    return -value if sign else value


class C3D:
    def __init__(self, path):
        self.d = d = open(path, "rb").read()
        po = (d[0] - 1) * 512
        self.proc = d[po + 3]
        self.e = ">" if self.proc == 86 else "<"
        word = lambda n: struct.unpack(self.e + "H", d[2 * (n - 1):2 * n])[0]
        self.points, self.analog = word(2), word(3)
        self.first, self.last = word(4), word(5)
        self.scale, self.rate = self.real(d[12:16]), self.real(d[20:24])
        self.data_start = word(9)
        self.params = {}
        groups, raw = {}, []
        i = po + 4
        while i + 2 <= len(d):
            n = abs(struct.unpack("b", d[i:i + 1])[0])
            gid = struct.unpack("b", d[i + 1:i + 2])[0]
            if n == 0:
                break
            name = d[i + 2:i + 2 + n].decode("latin1").upper()
            nxt = struct.unpack(self.e + "H", d[i + 2 + n:i + 4 + n])[0]
            j = i + 4 + n
            if gid < 0:
                groups[-gid] = name
            else:
                t = struct.unpack("b", d[j:j + 1])[0]
                dims = list(d[j + 2:j + 2 + d[j + 1]])
                j += 2 + len(dims)
                count = 1
                for x in dims:
                    count *= x
                raw.append((gid, name, t, dims, d[j:j + abs(t) * count]))
            if nxt == 0:
                break
            i += 2 + n + nxt
        for gid, name, t, dims, data in raw:
            self.params[groups.get(gid, "?") + ":" + name] = (t, dims, data)

    def real(self, b):
        return vax_f(b) if self.proc == 85 else struct.unpack(self.e + "f", b)[0]

    def strings(self, key):
        if key not in self.params:
            return []
        t, dims, data = self.params[key]
        if len(dims) < 2:
            return [data.decode("latin1").strip(" \0")]
        L = dims[0]
        return [data[k * L:(k + 1) * L].decode("latin1").strip(" \0") for k in range(len(data) // L)]

    def labels(self):
        out, k = self.strings("POINT:LABELS"), 2
        while "POINT:LABELS%d" % k in self.params:
            out += self.strings("POINT:LABELS%d" % k)
            k += 1
        out = out[:self.points]
        return out + [""] * (self.points - len(out))

    def model_outputs(self):
        names = set()
        for g in MODEL_OUTPUT_GROUPS:
            names.update(s for s in self.strings("POINT:" + g) if s)
        return names

    def samples(self):
        """Per frame, per point: (x, y, z, residual_valid)."""
        is_float = self.scale < 0
        size = 4 if is_float else 2
        frame_bytes = (4 * self.points + self.analog) * size
        base = (self.data_start - 1) * 512
        frames = min((len(self.d) - base) // frame_bytes, self.last - self.first + 1)
        out = []
        for f in range(frames):
            row = []
            for p in range(self.points):
                at = base + f * frame_bytes + 4 * size * p
                if is_float:
                    x, y, z, r = (self.real(self.d[at + 4 * k:at + 4 * k + 4]) for k in range(4))
                    ok = (not math.isnan(r)) and 0 <= r < 32768
                else:
                    ix, iy, iz, r = struct.unpack(self.e + "4h", self.d[at:at + 8])
                    x, y, z, ok = ix * self.scale, iy * self.scale, iz * self.scale, r >= 0
                row.append((x, y, z, ok))
            out.append(row)
        return out


def facts(path):
    c = C3D(path)
    labels = c.labels()
    outputs = c.model_outputs()
    kept = [i for i, l in enumerate(labels) if not (l and l in outputs)]
    samples = c.samples()
    any_valid = any(s[3] for row in samples for i, s in enumerate(row) if i in set(kept))
    gaps = []
    for i in kept:
        n = 0
        for row in samples:
            x, y, z, ok = row[i]
            finite = all(math.isfinite(v) for v in (x, y, z))
            if not finite or (not ok and (any_valid or (x, y, z) == (0, 0, 0))):
                n += 1
        gaps.append(n)
    rate_p = c.params.get("POINT:RATE")
    rate = c.real(rate_p[2][:4]) if rate_p and rate_p[0] == 4 else c.rate
    return {
        "file": os.path.basename(path), "frames": len(samples), "rate": rate,
        "points": c.points, "markers": len(kept), "first_label": labels[kept[0]] if kept else "",
        "gaps": gaps,
    }


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    folder = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "..", "..", "shared",
                                                                 "data", "motion", "c3d")
    for name in sorted(os.listdir(folder)):
        if not name.endswith(".c3d"):
            continue
        f = facts(os.path.join(folder, name))
        print('{"%s", %d, %r, %d, %d, "%s", %d},' % (f["file"], f["frames"], f["rate"], f["points"],
                                                     f["markers"], f["first_label"], sum(f["gaps"])))
        print("    // gaps per marker: {%s}" % ", ".join(str(g) for g in f["gaps"]))


if __name__ == "__main__":
    main()
