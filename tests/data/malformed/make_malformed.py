#!/usr/bin/env python3
"""Writes the crafted malformed inputs of tests/data/malformed/ and their table, expected.tsv.

Each case is one small file (a dance folder: one folder; an AMC: a folder with its ASF) that a
reader must refuse with an InputError whose message holds the given text (and the file's name):
truncated at each section, lying counts, NaN/Inf, negative rates, gigantic dimensions, a wrong
processor flag, binary junk with a valid extension. tests/io/malformed_test.cpp reads the table.
Regenerate: python3 tests/data/malformed/make_malformed.py (the files are committed; the script
is the record of what each holds). Standard library only.
"""
import json
import math
import os
import shutil
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = []  # (relative path read, expected substring)
JUNK = bytes((i * 197 + 13) % 256 for i in range(700))  # fixed "random" bytes


def put(rel, content, expected, read=None):
    """Writes `content` at rel (bytes or str) and records that reading `read` (default rel) fails
    with `expected` in the message."""
    path = os.path.join(HERE, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(content if isinstance(content, bytes) else content.encode())
    CASES.append((read or rel, expected))


# ---- TRC ------------------------------------------------------------------------------------
TRC_HEAD = ("PathFileType\t4\t(X/Y/Z)\tm.trc\n"
            "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n")
TRC_NAMES = "Frame#\tTime\tA\t\t\tB\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n"
TRC_ROWS = "1\t0.00\t1\t2\t3\t4\t5\t6\n2\t0.02\t1\t2\t3\t4\t5\t6\n"


def trc(values="50\t50\t2\t2\tmm\n", names=TRC_NAMES, rows=TRC_ROWS):
    return TRC_HEAD + values + names + rows


put("trc/truncated-after-keys.trc", TRC_HEAD, "line 3: the file ends in its header")
put("trc/truncated-after-values.trc", TRC_HEAD + "50\t50\t2\t2\tmm\n", "line 4: the file ends in its header")
put("trc/no-data-lines.trc", trc(rows=""), "line 6: the file holds no data lines")
put("trc/negative-rate.trc", trc("-50\t-50\t2\t2\tmm\n"), "line 3: DataRate: expected a positive number of frames per second, found \"-50\"")
put("trc/nan-rate.trc", trc("nan\tnan\t2\t2\tmm\n"), "line 3: DataRate: expected a positive number of frames per second, found \"nan\"")
put("trc/inf-coordinate.trc", trc(rows="1\t0.00\t1\tinf\t3\t4\t5\t6\n"), "line 7: A Y (column 4): expected a number or an empty field, found \"inf\"")
put("trc/text-coordinate.trc", trc(rows="1\t0.00\t1\t2\tz\t4\t5\t6\n"), "line 7: A Z (column 5): expected a number or an empty field, found \"z\"")
put("trc/unknown-unit.trc", trc("50\t50\t2\t2\tfurlongs\n"), "line 3: Units: expected mm, cm or m, found \"furlongs\"")
put("trc/binary-junk.trc", JUNK, "line 1: expected a TRC header")

# ---- BVH ------------------------------------------------------------------------------------
BVH_HIER = ("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n"
            "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
            "\tJOINT Knee\n\t{\n\t\tOFFSET 0 -40 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
            "\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 -40 0\n\t\t}\n\t}\n}\n")


def bvh(motion="MOTION\nFrames: 2\nFrame Time: 0.04\n", rows="0 90 0 0 0 0 0 0 0\n1 90 0 0 0 0 10 0 0\n",
        hier=BVH_HIER):
    return hier + motion + rows


put("bvh/truncated-in-hierarchy.bvh", BVH_HIER[:BVH_HIER.index("\tJOINT Knee") + 30], "line 8: expected the z of OFFSET (a number), found the end of the file")
put("bvh/truncated-before-motion.bvh", BVH_HIER, "line 15: expected MOTION after the hierarchy, found the end of the file")
put("bvh/truncated-before-frame-time.bvh", BVH_HIER + "MOTION\nFrames: 2\n", "line 17: expected 'Frame Time:', found the end of the file")
put("bvh/negative-frame-time.bvh", bvh("MOTION\nFrames: 2\nFrame Time: -0.04\n"), "line 18: expected a frame time in seconds (> 0) after 'Frame Time:', found '-0.04'")
put("bvh/nan-frame-time.bvh", bvh("MOTION\nFrames: 2\nFrame Time: nan\n"), "line 18: expected a frame time in seconds (> 0) after 'Frame Time:', found 'nan'")
put("bvh/zero-frame-time.bvh", bvh("MOTION\nFrames: 2\nFrame Time: 0\n"), "line 18: expected a frame time in seconds (> 0) after 'Frame Time:', found '0'")
put("bvh/inf-value.bvh", bvh(rows="0 90 0 0 0 0 0 0 0\n1 90 inf 0 0 0 10 0 0\n"), "line 20: value 3 of frame 1 (Hips Zposition): expected a number, found 'inf'")
put("bvh/short-frame-line.bvh", bvh(rows="0 90 0 0 0 0 0 0 0\n1 90 0 0 0\n"), "line 20: frame 1 holds 5 values, the hierarchy's CHANNELS need 9")
put("bvh/channel-count-lies.bvh",
    bvh(hier=BVH_HIER.replace("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation")), "line 10: expected a channel name (Xposition … Zrotation; CHANNELS says 4, 3 given), found 'End'")
put("bvh/gigantic-channel-count.bvh",
    bvh(hier=BVH_HIER.replace("CHANNELS 3 Zrotation", "CHANNELS 99999999999 Zrotation")), "line 9: expected a channel count (0 to 6), found '99999999999'")
put("bvh/unbalanced-braces.bvh", bvh(hier=BVH_HIER.replace("\t}\n}\n", "\t}\n")), "line 15: expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint Hips (1 braces still open), found 'MOTION'")
put("bvh/no-frames.bvh", bvh("MOTION\nFrames: 0\nFrame Time: 0.04\n", rows=""), "line 18: expected frame lines after 'Frame Time:', found the end of the file (Frames: says 0)")
put("bvh/binary-junk.bvh", JUNK, "line 2: expected HIERARCHY")

# ---- ASF/AMC ----------------------------------------------------------------------------------
ASF = """:version 1.10
:name m
:units
  mass 1.0
  length 0.45
  angle deg
:root
  order TX TY TZ RX RY RZ
  axis XYZ
  position 0 0 0
  orientation 0 0 0
:bonedata
  begin
    id 1
    name femur
    direction 0 -1 0
    length 10
    axis 0 0 0 XYZ
    dof rx ry
    limits (-180 180)
           (-180 180)
  end
:hierarchy
  begin
    root femur
  end
"""
AMC = ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\nfemur 1 2\n2\nroot 0 0 0 0 0 0\nfemur 3 4\n"


def amc_case(name, asf, amc, expected):
    put(f"amc/{name}/m.asf", asf, expected, read=f"amc/{name}/m.amc")
    CASES.pop()
    put(f"amc/{name}/m.amc", amc, expected)


amc_case("asf-truncated-in-bonedata", ASF[:ASF.index("    dof")], AMC, "m.asf: line 18: expected 'end' closing the bone block begun at line 13")
amc_case("asf-no-hierarchy-end", ASF.replace("    root femur\n  end\n", "    root femur\n"), AMC, "m.asf: line 25: expected 'end' closing the :hierarchy begun at line 23")
amc_case("asf-unknown-bone-in-hierarchy", ASF.replace("root femur", "root femur tibia"), AMC, "m.asf: line 25: expected a child bone name, found 'tibia' (not in :bonedata)")
amc_case("asf-nan-length", ASF.replace("length 10", "length nan"), AMC, "m.asf: line 17: expected a bone length (a number ≥ 0), found 'nan'")
amc_case("asf-negative-units", ASF.replace("length 0.45", "length -0.45"), AMC, "m.asf: line 5: expected a length multiplier > 0, found '-0.45'")
amc_case("amc-value-not-a-number", ASF, AMC.replace("femur 3 4", "femur 3 x"), "m.amc: line 8: value 2 of bone femur: expected a number, found 'x'")
amc_case("amc-inf-value", ASF, AMC.replace("femur 3 4", "femur 3 inf"), "m.amc: line 8: value 2 of bone femur: expected a number, found 'inf'")
amc_case("amc-too-few-values", ASF, AMC.replace("femur 3 4", "femur 3"), "m.amc: line 8: bone femur has 2 dofs in the ASF, so expected 2 values, found 1")
amc_case("amc-unknown-bone", ASF, AMC.replace("femur 3 4", "tibia 3 4"), "m.amc: line 8: unknown bone 'tibia'")
amc_case("amc-frame-numbers-skip", ASF, AMC.replace("\n2\n", "\n5\n"), "m.amc: line 6: expected frame number 2, found 5 (frame numbers must count up by one)")
amc_case("amc-gigantic-frame-number", ASF, AMC.replace("\n2\n", "\n99999999999999999999\n"), "m.amc: line 6: expected a frame number, found '99999999999999999999'")
amc_case("amc-binary-junk", ASF, JUNK, "m.amc: line 2: expected a frame number")

# ---- dance folder -------------------------------------------------------------------------------
def dance(name, skeletons, config, expected):
    put(f"dance/{name}/skeletons.json", skeletons, expected, read=f"dance/{name}")
    CASES.pop()
    put(f"dance/{name}/config.json", config, expected, read=f"dance/{name}")


FRAME = [[float(j), 100.0 + j, 2.0 * j] for j in range(23)]
GOOD = json.dumps({"length": 2, "center": [[0, 90, 0], [1, 90, 0]], "skeletons": [FRAME, FRAME]})
CONFIG = '{"start_position": 0, "end_position": 2}'
dance("truncated-skeletons", GOOD[: len(GOOD) // 2], CONFIG, "skeletons.json: byte 503: malformed JSON (the file ends early: truncated?)")
dance("truncated-config", GOOD, CONFIG[:20], "config.json: byte 21: malformed JSON (the file ends early: truncated?)")
dance("lying-length", GOOD.replace('"length": 2', '"length": 4000000000'), CONFIG, "skeletons.json: length: says 4000000000 frames, but center and skeletons hold 2")
dance("nan-literal", GOOD.replace("100.0", "NaN", 1), CONFIG, "skeletons.json: byte 72: malformed JSON")
dance("number-overflow", GOOD.replace("100.0", "1e999", 1), CONFIG, "skeletons.json: byte 76: malformed JSON: [json.exception.out_of_range.406] number overflow parsing '1e999'")
dance("negative-start", GOOD, '{"start_position": -5, "end_position": 2}', "config.json: start_position: must be ≥ 0, found -5")
dance("binary-junk", JUNK, CONFIG, "skeletons.json: byte 2: malformed JSON")

# ---- C3D ----------------------------------------------------------------------------------------
def c3d(points=1, first=1, last=2, scale=-1.0, data_start=3, rate=100.0, processor=84,
        blocks=1, used=None, data=None, params=True):
    """An Intel C3D: header, one parameter block (POINT:USED, POINT:RATE), float frames."""
    h = bytearray(512)
    h[0] = 2
    h[1] = 0x50
    struct.pack_into("<HHHHH", h, 2, points, 0, first, last, 0)
    struct.pack_into("<f", h, 12, scale)
    struct.pack_into("<HH", h, 16, data_start, 0)
    struct.pack_into("<f", h, 20, rate)
    p = bytearray(512)
    p[2] = blocks
    p[3] = processor
    if params:
        rec = bytearray()
        name = b"POINT"
        rec += struct.pack("<bb", len(name), -1) + name + struct.pack("<h", 3) + b"\x00"
        for pname, fmt, value in ((b"USED", "<H", used if used is not None else points),
                                  (b"RATE", "<f", rate)):
            # type (2: int16, 4: float), no dimensions (a scalar), the value, no description
            body = struct.pack("<bb", 2 if fmt == "<H" else 4, 0) + struct.pack(fmt, value) + b"\x00"
            nxt = 2 + len(body)
            rec += struct.pack("<bb", len(pname), 1) + pname + struct.pack("<h", nxt) + body
        rec += b"\x00\x00"
        p[4:4 + len(rec)] = rec
    if data is None:
        frames = max(0, last - first + 1)
        data = b"".join(struct.pack("<ffff", 1.0 * i, 2.0, 3.0, 0.0) for i in range(frames * points))
    return bytes(h) + bytes(p) + data


put("c3d/empty.c3d", b"", "byte 0: the file is empty")
put("c3d/truncated-header.c3d", c3d()[:100], "byte 100: the header is incomplete")
put("c3d/not-a-c3d-key.c3d", b"\x02\x51" + c3d()[2:], "byte 1: expected the C3D key 0x50, found 0x51")
put("c3d/parameters-past-the-end.c3d", b"\x09" + c3d()[1:600], "byte 4096: the parameter section (block 9) starts past the end of the file")
put("c3d/wrong-processor.c3d", c3d(processor=90), "byte 515: expected the processor type 84 (Intel), 85 (DEC) or 86 (MIPS), found 90")
put("c3d/big-endian-flag-on-intel-data.c3d", c3d(processor=86), "byte 392704: the data section starts at block 768 (header word 9), at or past the end")
put("c3d/negative-rate.c3d", c3d(rate=-100.0), "byte 20: the frame rate (header words 11–12) is -100, POINT:RATE -100")
put("c3d/nan-rate.c3d", c3d(rate=math.nan), "byte 20: the frame rate (header words 11–12) is nan, POINT:RATE nan")
put("c3d/gigantic-point-count.c3d", c3d(points=65535, used=65535, data=b"\x00" * 64), "byte 1088: the data section (block 3, byte 1024) holds 64 bytes, less than one frame of 1048560 bytes")
put("c3d/data-start-past-the-end.c3d", c3d(data_start=4000), "byte 2047488: the data section starts at block 4000")
put("c3d/binary-junk.c3d", b"\x02\x50" + JUNK, "byte 515: expected the processor type")

# ---- audio (WAV) ---------------------------------------------------------------------------------
def wav(channels=1, rate=8000, bits=16, fmt_tag=1, frames=80, data_size=None, cut=None):
    samples = b"".join(struct.pack("<h", (i * 300) % 20000) for i in range(frames * channels))
    block = channels * bits // 8
    fmt = struct.pack("<HHIIHH", fmt_tag, channels, rate, rate * block, block, bits)
    data_len = len(samples) if data_size is None else data_size
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt + b"data" + struct.pack("<I", data_len) + samples
    out = b"RIFF" + struct.pack("<I", len(body)) + body
    return out if cut is None else out[:cut]


put("audio/truncated-in-fmt.wav", wav(cut=30), "cannot decode audio: Error in WAV file. No 'data' chunk marker.")
put("audio/zero-channels.wav", wav(channels=0), "cannot decode audio: Channel count is zero.")
put("audio/zero-rate.wav", wav(rate=0), "cannot decode audio: Internal error : SF_INFO struct incomplete.")
put("audio/unknown-encoding.wav", wav(fmt_tag=0x7777), "cannot decode audio: Error in WAV/W64/RF64 file. Malformed 'fmt ' chunk.")
put("audio/binary-junk.wav", JUNK, "cannot decode audio: Format not recognised.")
put("audio/empty.wav", b"", "cannot decode audio: Format not recognised.")


def main():
    with open(os.path.join(HERE, "expected.tsv"), "w") as f:
        f.write("# file (relative to this folder)\tsubstring of the InputError's message "
                "(written by make_malformed.py)\n")
        for rel, expected in CASES:
            f.write(f"{rel}\t{expected}\n")
    print(f"{len(CASES)} cases", file=sys.stderr)


if __name__ == "__main__":
    main()
