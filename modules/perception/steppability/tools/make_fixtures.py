#!/usr/bin/python3
"""Copies the committed test fixtures out of a data set: every k-th frame of the held-out test split
(split.json written by train.py) or of a benchmark-frame set, renumbered, with their manifest lines.
  make_fixtures.py --data DIR [--split RUN/split.json] --count N --out tests/perception/steppability/data/SET
"""
import argparse
import csv
import json
import os
import shutil


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--data", required=True)
    p.add_argument("--split", default="", help="train.py's split.json: take frames of its test split")
    p.add_argument("--count", type=int, default=30)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    rows = list(csv.DictReader(open(os.path.join(a.data, "manifest.csv"))))
    pool = list(range(len(rows)))
    if a.split:
        test = set(json.load(open(a.split))["test"])
        pool = [i for i in pool if int(rows[i]["index"]) in test]
    step = max(1, len(pool) // a.count)
    pick = pool[step // 2::step][:a.count]
    if os.path.isdir(a.out):
        shutil.rmtree(a.out)
    os.makedirs(os.path.join(a.out, "frames"))
    fields = list(rows[0].keys())
    with open(os.path.join(a.out, "manifest.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, lineterminator="\n")
        w.writeheader()
        for n, i in enumerate(pick):
            r = dict(rows[i])
            for k in ("depth", "label"):
                dst = "frames/%06d_%s.png" % (n, k)
                shutil.copyfile(os.path.join(a.data, r[k]), os.path.join(a.out, dst))
                r[k] = dst
            r["index"] = str(n)
            w.writerow(r)
    print("%d frames -> %s" % (len(pick), a.out))


if __name__ == "__main__":
    main()
