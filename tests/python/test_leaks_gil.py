"""No reference leaks over 1,000 calls; the GIL is released while the library computes."""

import gc
import sys
import threading
import time
import tracemalloc

import numpy as np

import keypose

CALLS = 1000
# Whole analyses are slower (the song's beat tracking, ~60 ms for the 20-s demo): 200 of them. A
# leaked result per call would still be 200 x 276 kB, far above MAX_RSS_GROWTH_BYTES.
ANALYSIS_CALLS = 200
# Python memory still allocated after 1,000 calls and a collection, beyond the first call's:
# a leak of one small object per call (a list, an array header: >= 56 bytes) would exceed it.
MAX_TRACED_GROWTH_BYTES = 48 * 1024
# Resident memory growth over 1,000 calls, beyond the first 100 (allocator caches settle):
# a leaked result (the demo's motion alone is 500 x 23 x 3 doubles = 276 kB) would exceed it.
MAX_RSS_GROWTH_BYTES = 8 * 1024 * 1024


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def measure(call, calls=CALLS):
    """(traced Python bytes, RSS bytes) grown over `calls` calls after a warm-up."""
    for _ in range(min(100, calls // 2)):
        call()
    gc.collect()
    rss0 = rss_bytes()
    tracemalloc.start()
    call()
    gc.collect()
    traced0, _ = tracemalloc.get_traced_memory()
    for _ in range(calls):
        call()
    gc.collect()
    traced1, _ = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return traced1 - traced0, rss_bytes() - rss0


def test_views_do_not_leak_references(demo_input):
    motion = keypose.read_motion(str(demo_input))
    analysis = keypose.analysis(motion)
    basis = analysis.keypose_basis
    before = (sys.getrefcount(motion), sys.getrefcount(analysis), sys.getrefcount(basis))
    for _ in range(CALLS):
        p = motion.positions
        s = motion.status
        e = analysis.pauses.energy_global_m_s
        lat = basis.latent
        rec = basis.reconstruction_m
        b = analysis.beats_s
        del p, s, e, lat, rec, b
    gc.collect()
    assert (sys.getrefcount(motion), sys.getrefcount(analysis), sys.getrefcount(basis)) == before
    # A view holds its owner while it lives, and lets go when it dies.
    view = motion.positions
    assert sys.getrefcount(motion) == before[0] + 1
    del view
    assert sys.getrefcount(motion) == before[0]


def test_repeated_calls_do_not_leak(demo_input):
    motion = keypose.read_motion(str(demo_input))
    poses = keypose.pose_frames(motion)
    basis = keypose.Basis.fit(poses, np.arange(0, motion.frames, 10))
    signal = np.sin(np.arange(8000 * 2, dtype=np.float32) * 0.05)

    def stages():
        m = keypose.read_motion(str(demo_input))
        pauses = keypose.find_pauses(m)
        latent = basis.project(poses, 3)
        back = basis.reconstruct(latent)
        keypose.track_beats(signal, rate_hz=8000.0)
        return pauses.energy_global_m_s.sum() + back[0, 0] + m.positions[0, 0, 0]

    traced, rss = measure(stages)
    assert traced < MAX_TRACED_GROWTH_BYTES, traced
    assert rss < MAX_RSS_GROWTH_BYTES, rss


def test_repeated_analyses_do_not_leak(demo_input):
    motion = keypose.read_motion(str(demo_input))

    def run():
        return keypose.analysis(motion).keypose_basis.latent.shape

    traced, rss = measure(run, ANALYSIS_CALLS)
    assert traced < MAX_TRACED_GROWTH_BYTES, traced
    assert rss < MAX_RSS_GROWTH_BYTES, rss


def test_errors_do_not_leak(tmp_path):
    missing = str(tmp_path / "missing.c3d")

    def fail():
        try:
            keypose.read_motion(missing)
        except keypose.InputError:
            pass

    traced, rss = measure(fail)
    assert traced < MAX_TRACED_GROWTH_BYTES, traced


class Ticker:
    """A thread that records the time of each of its turns (~0.5 ms apart when it can run)."""

    def __init__(self):
        self.times = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run)

    def _run(self):
        while not self._stop.is_set():
            self.times.append(time.perf_counter())
            time.sleep(0.0005)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def inside(self, start, end):
        return sum(start < t < end for t in self.times)


# Turns the ticker must take inside each long call: with the GIL held for the call it takes at
# most one or two (a switch between the caller's time stamp and the call); released, hundreds.
MIN_TICKS_PER_CALL = 20


def assert_runs_without_the_gil(call, calls=3):
    intervals = []
    with Ticker() as ticker:
        for _ in range(calls):
            start = time.perf_counter()
            call()
            intervals.append((start, time.perf_counter()))
    for start, end in intervals:
        assert end - start > 0.05, "the call is too short to tell"
        assert ticker.inside(start, end) >= MIN_TICKS_PER_CALL, (ticker.inside(start, end), end - start)


def test_analysis_releases_the_gil(tmp_path):
    from conftest import run_cli
    # Long enough (10 minutes of dance: ~0.2 s of analysis here) that a machine several times
    # faster still spends well over 50 ms in each call.
    run_cli("demo", "--out", tmp_path / "demo", "--duration-s", 600, "--report", "none")
    motion = keypose.read_motion(str(tmp_path / "demo" / "input"))
    assert_runs_without_the_gil(lambda: keypose.analyze(motion))
    assert_runs_without_the_gil(lambda: keypose.read_motion(str(tmp_path / "demo" / "input")))


def test_beat_tracking_releases_the_gil():
    rate = 22050.0
    t = np.arange(int(rate * 900), dtype=np.float32) / rate
    signal = (np.sin(2 * np.pi * 2.0 * t) > 0.99).astype(np.float32) * np.sin(2 * np.pi * 440 * t)
    beats = {}

    def track():
        beats["r"] = keypose.track_beats(signal, rate_hz=rate)

    assert_runs_without_the_gil(track, calls=2)
    assert abs(beats["r"].tempo_bpm - 120.0) < 2.0  # two clicks per second


def test_parallel_analyses_give_the_same_numbers(demo_input):
    # Without the GIL, analyses run truly in parallel; the library shares nothing between them
    # but FFTW's planner, which it serialises.
    from concurrent.futures import ThreadPoolExecutor
    expected = keypose.analyze(str(demo_input))
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(lambda _: keypose.analyze(str(demo_input)), range(8)))
    assert all(r == expected for r in results)
