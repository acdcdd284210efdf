"""Reads while an edit is being checked (issue 29): `semform serve` on a model,
GET /api/model and GET /api/check timed while the server is idle (the
baseline, in the same run) and while a long edit runs (a refused value with
its interval search), by the wall clock of this client.

    python3 bench/serve/bench_reads_during_edit.py BIN MODEL OPS_JSON [--voxel-size H]
"""

import json
import statistics
import subprocess
import sys
import threading
import time
import urllib.request


def main():
    binary, model, ops = sys.argv[1], sys.argv[2], sys.argv[3]
    extra = sys.argv[4:]
    proc = subprocess.Popen([binary, "serve", model, "--port", "0", *extra], stdout=subprocess.PIPE, text=True)
    url = proc.stdout.readline().split()[1].rstrip("/")

    def get(path):
        t = time.perf_counter()
        with urllib.request.urlopen(url + path, timeout=600) as r:
            r.read()
            status = r.status
        return status, (time.perf_counter() - t) * 1e3

    def post(path, body):
        req = urllib.request.Request(url + path, data=json.dumps(body).encode(), method="POST",
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=600) as r:
            return json.loads(r.read())

    try:
        get("/api/check")  # made once: kept for reads during the edit
        idle = {p: [get(p)[1] for _ in range(20)] for p in ("/api/model", "/api/check")}
        done = {}
        started = time.perf_counter()
        edit = threading.Thread(target=lambda: done.setdefault("r", post("/api/ops", json.load(open(ops)))))
        edit.start()
        while not json.loads(urllib.request.urlopen(url + "/api/status").read())["busy"]:
            time.sleep(0.002)
        busy = {"/api/model": [], "/api/check": []}
        while edit.is_alive():
            for p in busy:
                status, ms = get(p)
                if edit.is_alive() and status == 200:
                    busy[p].append(ms)
            time.sleep(0.05)
        edit.join()
        took = time.perf_counter() - started
        print("edit took %.1f s (committed %d)" % (took, done["r"]["committed"]))
        for p in busy:
            if not busy[p]:
                print("%-11s no reads while busy" % p)
                continue
            print("%-11s idle median %.2f ms (baseline) | during the edit: %d reads, median %.2f ms, max %.2f ms"
                  % (p, statistics.median(idle[p]), len(busy[p]), statistics.median(busy[p]), max(busy[p])))
    finally:
        proc.terminate()
        proc.wait(timeout=30)


if __name__ == "__main__":
    main()
