"""What the projected class view costs the server: one GET /class of a class of N people
with M tabs running, and the progress file a running tab writes when its trial changes.

    python benchmarks/class_view.py [--people 30] [--running 30] [--repeat 50]

Builds a real class folder (N people of Experiment III, real runs of the virtual
participant, added as people), M progress files (app/lab/class_progress.py), then
times `GET /class` through a real front door (`FrontServer`, loopback, no token) and
`ProgressFile.show` of a new trial. Prints the median and the worst, in ms.
"""

from __future__ import annotations

import argparse
import http.client
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class _Pool:
    def choose(self, address):
        return (1, 1, 1), None

    def stats(self, last=None):
        return {}


def main() -> None:
    from app.lab.class_dir import ClassDir, FinishedRun
    from app.lab.class_progress import Progress, ProgressFile
    from app.lab.experiment import ParticipantJob, run_participant
    from app.web.server.routes import serve_class
    from app.web.workers.front import FrontServer

    ap = argparse.ArgumentParser()
    ap.add_argument("--people", type=int, default=30)
    ap.add_argument("--running", type=int, default=30)
    ap.add_argument("--repeat", type=int, default=50)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cd = ClassDir(folder)
        for i in range(a.people):
            rows = run_participant(ParticipantJob("III", i, 0, practice=False)).rows
            cd.add(FinishedRun("III", "human", tuple(rows)))
        tabs = [ProgressFile(folder) for _ in range(a.running)]
        for k, tab in enumerate(tabs):
            tab.show(Progress("human", 1 + k % 36, 36, "main"))
        server = FrontServer("127.0.0.1", 0, None)
        serve_class(server.door, cd, "http://192.0.2.2:8080/?token=abcdefghijklmnopqrstuvwx")
        server.serve(_Pool())
        gets, writes = [], []
        try:
            for r in range(a.repeat):
                t0 = time.perf_counter()
                conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
                conn.request("GET", "/class", headers={"Host": f"127.0.0.1:{server.port}"})
                body = conn.getresponse().read()
                conn.close()
                gets.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                tabs[0].show(Progress("human", 2 + r % 30, 36, "main"))
                writes.append(time.perf_counter() - t0)
        finally:
            server.stop()
            cd.close()
    print(f"class of {a.people} people, {a.running} running; page {len(body)} bytes")
    for name, xs in (("GET /class", gets), ("progress write", writes)):
        ms = [1000 * x for x in xs]
        print(f"{name:>15}: median {statistics.median(ms):.2f} ms, worst {max(ms):.2f} ms")


if __name__ == "__main__":
    main()
