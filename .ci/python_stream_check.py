"""End to end from Python: `cushion run --publish` and the zero-copy numpy subscriber
`hosts/stream/python/monitor.py` as separate processes. Every frame arrives, in order, none
lost, and the last frame's pressures equal the run's own last ParaView frame.

Usage: python python_stream_check.py CUSHION_BINARY OUT_DIR
"""
import json
import os
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

cushion, out = sys.argv[1], Path(sys.argv[2])
here = Path(__file__).resolve().parent
stream = f"cushion-ci-py-{os.getpid()}"
monitor = subprocess.Popen(
    [sys.executable, str(here.parent / "hosts/stream/python/monitor.py"), stream, "--json",
     "--wait", "60", "--plot", str(out) + "_last.png"],
    stdout=subprocess.PIPE, text=True)
time.sleep(2.0)
run = subprocess.run([cushion, "run", "two-layer-box", "--publish", stream, "--out", str(out),
                      "--set", "end_time=0.1"], capture_output=True, text=True)
assert run.returncode == 0, run.stderr
lines, _ = monitor.communicate(timeout=120)
assert monitor.returncode == 0, "monitor.py failed"
frames = [json.loads(l) for l in lines.splitlines() if l.startswith("{")]
summary = json.loads((out / "summary.json").read_text())
assert len(frames) == summary["steps"], (len(frames), summary["steps"])
assert [f["frame"] for f in frames] == list(range(len(frames))), "frames out of order"
assert frames[-1]["lost"] == 0
last = ET.parse(out / "frames.pvd").getroot().find("Collection").findall("DataSet")[-1]
text = (out / last.get("file")).read_text()
block = re.search(r'Name="pressure"[^>]*>([^<]*)<', text).group(1)
p = np.array([float(v) for v in block.split()])
assert abs(p.sum() - frames[-1]["p_sum"]) <= 1e-9 * abs(p.sum()), (p.sum(), frames[-1]["p_sum"])
assert Path(str(out) + "_last.png").stat().st_size > 1000
print(f"python subscriber: {len(frames)} frames in order, none lost, last frame equal to the run's output")
