#!/usr/bin/env python3
"""Tally tools/mutate logs: per file and operator, killed / survived / invalid."""
import re, sys, collections
LINE = re.compile(r"^\[(\d+)/(\d+)\] (\S+?):(\d+): (\w+): .*?: (killed|SURVIVED|invalid)")
tot = collections.Counter(); per = collections.defaultdict(collections.Counter)
seen = {}
for path in sys.argv[1:]:
    for l in open(path):
        m = LINE.match(l)
        if not m: continue
        f = m.group(3).split('/')[-1]; op = m.group(5); v = m.group(6)
        per[f][v] += 1; tot[v] += 1; per[f]['ops:' + op] += 1
print(f"{'file':14} {'run':>5} {'killed':>7} {'surv':>5} {'invalid':>8}")
for f in sorted(per):
    c = per[f]
    print(f"{f:14} {c['killed']+c['SURVIVED']+c['invalid']:5} {c['killed']:7} {c['SURVIVED']:5} {c['invalid']:8}")
print(f"{'all':14} {sum(tot.values()):5} {tot['killed']:7} {tot['SURVIVED']:5} {tot['invalid']:8}")
