#!/usr/bin/env python3
"""One edit on a family model, re-checked and its cells and overlaps updated,
in a persistent session (issue 26: in-process edits in milliseconds on the
new families). Run with PYTHONPATH=build/python from the source folder:

  for f in oblique:100 lofted:20 swept:100 rods:100; do
    /usr/bin/python3 bench/families/families.py ${f%:*} ${f#*:} > /tmp/fm_${f%:*}_${f#*:}.json; done
  PYTHONPATH=build/python /usr/bin/python3 bench/families/edit_latency.py
"""
import time

import semform

for fam, fid, param, vals in [('oblique_100', 'cyl7', 'radius', [3.0, 3.2]), ('lofted_20', 'loft3', 'a1', [6.0, 6.3]), ('swept_100', 'rib5', 'radius', [2.0, 2.2]), ('rods_100', 'rod7', 'height', [60, 62])]:
    m = semform.Model.load(f'/tmp/fm_{fam}.json')
    t0 = time.perf_counter(); m.cells(); t1 = time.perf_counter()
    times = []
    for v in vals * 2:
        a = time.perf_counter()
        m.apply([{"op": "modify", "feature": fid, "params": {param: v}}], accept=True)
        m.cells()
        times.append(time.perf_counter() - a)
    print(fam, 'first cells %.2f s' % (t1 - t0), 'edit+cells ms', ' '.join('%.0f' % (x * 1000) for x in times))
