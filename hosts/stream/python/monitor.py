"""Watch a running Cushion simulation from Python, zero-copy.

Beside a run (`cargo run --release -p cushion -- run dam-break-1p --publish dam`):

    pip install iceoryx2==0.10.0 numpy matplotlib
    python hosts/stream/python/monitor.py dam --frames 200 --plot dam.png

Each frame's payload is mapped into numpy arrays in place in shared memory (no copy); the
header is checked before use (layout version, sizes). Prints frame statistics; with --plot
draws the last frame's particles coloured by pressure (matplotlib). --json prints one JSON
line per frame (used by the tests).
"""

import argparse
import ctypes
import json
import sys

import numpy as np
import iceoryx2 as iox2

LAYOUT_VERSION = 1
FLAG_LAST = 1


class FrameHeader(ctypes.Structure):
    """Mirror of `cushion_stream::FrameHeader` (#[repr(C)])."""

    _fields_ = [
        ("layout_version", ctypes.c_uint32),
        ("dimension", ctypes.c_uint32),
        ("frame", ctypes.c_uint64),
        ("step", ctypes.c_uint64),
        ("time", ctypes.c_double),
        ("dt", ctypes.c_double),
        ("residual", ctypes.c_double),
        ("particles", ctypes.c_uint32),
        ("phases", ctypes.c_uint32),
        ("per_phase", ctypes.c_uint32 * 4),
        ("solver_iterations", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
        ("sent_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        return "CushionFrameHeader"


def arrays(header, payload):
    """numpy views of a frame's arrays, in place (see `cushion_stream::FrameLayout`)."""
    n = header.particles
    if header.layout_version != LAYOUT_VERSION:
        raise ValueError(f"frame layout {header.layout_version}, this reader knows {LAYOUT_VERSION}")
    # iceoryx2 0.10's Python binding reports a received slice's length in bytes; accept either.
    if payload.len() not in (10 * n, 80 * n):
        raise ValueError(f"payload of {payload.len()} values for {n} particles")
    raw = np.ctypeslib.as_array(ctypes.cast(payload.as_ptr(), ctypes.POINTER(ctypes.c_double)), shape=(10 * n,))
    raw.flags.writeable = False
    return {
        "position": raw[0 : 3 * n].reshape(n, 3),
        "velocity": raw[3 * n : 6 * n].reshape(n, 3),
        "pressure": raw[6 * n : 7 * n],
        "phase": raw[7 * n : 8 * n],
        "free_surface": raw[8 * n : 9 * n],
        "mass": raw[9 * n : 10 * n],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("stream")
    ap.add_argument("--frames", type=int, default=0, help="stop after this many frames")
    ap.add_argument("--plot", help="PNG of the last frame, coloured by pressure")
    ap.add_argument("--json", action="store_true", help="one JSON line per frame")
    ap.add_argument("--wait", type=float, default=30.0, help="give up after this many seconds without a frame")
    a = ap.parse_args()

    iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
    node = iox2.NodeBuilder.new().create(iox2.ServiceType.Ipc)
    frames_name = iox2.ServiceName.new(f"{a.stream}/frames")
    service = (
        node.service_builder(frames_name)
        .publish_subscribe(iox2.Slice[ctypes.c_double])
        .user_header(FrameHeader)
        .history_size(0)
        .subscriber_max_buffer_size(4)
        .max_publishers(1)
        .max_subscribers(8)
        .enable_safe_overflow(True)
        .open_or_create()
    )
    subscriber = service.subscriber_builder().create()
    listener = node.service_builder(frames_name).event().open_or_create().listener_builder().create()
    timeout = iox2.Duration.from_millis(200)
    received, lost, expected, idle, last = 0, 0, None, 0.0, None
    while True:
        listener.timed_wait(timeout)
        got = False
        while True:
            sample = subscriber.receive()
            if sample is None:
                break
            got = True
            h = sample.user_header().contents
            v = arrays(h, sample.payload())
            if expected is not None:
                lost += max(0, h.frame - expected)
            expected = h.frame + 1
            received += 1
            p = v["pressure"]
            ke = 0.5 * float(np.sum(v["mass"] * np.sum(v["velocity"] ** 2, axis=1)))
            if a.json:
                print(json.dumps({"frame": h.frame, "step": h.step, "time": h.time, "particles": h.particles,
                                  "p_min": float(p.min()), "p_max": float(p.max()), "p_sum": float(p.sum()),
                                  "kinetic": ke, "lost": lost}), flush=True)
            elif received == 1 or h.flags & FLAG_LAST or received % 50 == 0:
                print(f"frame {h.frame} step {h.step} t = {h.time:.4f} s: {h.particles} particles, "
                      f"p {p.min():.1f} … {p.max():.1f} Pa, kinetic energy {ke:.4e} J, lost {lost}", flush=True)
            if a.plot:
                last = (v["position"][:, :2].copy(), p.copy(), h.time)
            done = h.flags & FLAG_LAST or (a.frames and received >= a.frames)
            del v, p
            sample.delete()
            if done:
                break
        else:
            pass
        if received and (h.flags & FLAG_LAST or (a.frames and received >= a.frames)):
            break
        idle = 0.0 if got else idle + 0.2
        if idle > a.wait:
            print(f"no frame for {a.wait:.0f} s, stopping", file=sys.stderr)
            break
    print(f"monitor.py: {received} frames received, {lost} lost", file=sys.stderr)
    if a.plot and last is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        xy, p, t = last
        fig, ax = plt.subplots(figsize=(8, 4))
        s = ax.scatter(xy[:, 0], xy[:, 1], c=p, s=4, cmap="viridis")
        fig.colorbar(s, label="gauge pressure (Pa)")
        ax.set_aspect("equal")
        ax.set_title(f"{a.stream}, t = {t:.3f} s")
        fig.savefig(a.plot, dpi=120)
        print(f"plot: {a.plot}", file=sys.stderr)


if __name__ == "__main__":
    main()
