#!/usr/bin/env python3
"""Checks a run's results.nde with h5py and the format's JSON Schemas: /Properties and
/Public/Setup validate against Properties-Schema-4.3.0.json and Setup-Schema-4.3.0.json, every
dataset the Setup names exists with the grid's shape, and the C-scans and gauges equal the
run's scans.csv and gauges.csv value for value (a cell keeps the sample with the strongest
echo, then the weaker back wall, as the writer documents).

Usage: nde_check.py RUN_DIR SCHEMA_DIR
"""
import csv
import json
import sys
import warnings

import h5py
import jsonschema
import numpy as np

warnings.filterwarnings("ignore", category=DeprecationWarning)
run, schemas = sys.argv[1], sys.argv[2]
f = h5py.File(f"{run}/results.nde", "r")


def text(ds):
    v = ds[()]
    v = v[0] if getattr(v, "shape", ()) else v
    return json.loads(v.decode() if isinstance(v, bytes) else v)


props, setup = text(f["Properties"]), text(f["Public/Setup"])
for doc, name in [(props, "Properties"), (setup, "Setup")]:
    schema = json.load(open(f"{schemas}/{name}-Schema-4.3.0.json"))
    # The schemas name properties "id" and point into them, which the newer resolver takes
    # for draft-4 ids; the classic resolver follows the pointers as written.
    resolver = jsonschema.RefResolver.from_schema(schema)
    errors = sorted(jsonschema.Draft4Validator(schema, resolver=resolver).iter_errors(doc),
                    key=lambda e: list(e.absolute_path))
    for e in errors[:10]:
        print(f"{name}: {list(e.absolute_path)}: {e.message[:300]}")
    assert not errors, f"{name} does not validate ({len(errors)} errors)"
assert setup["scenario"] == "General Mapping"

grid = setup["dataMappings"][0]["discreteGrid"]["dimensions"]
nu, nv, res = grid[0]["quantity"], grid[1]["quantity"], grid[0]["resolution"]
assert grid[0]["axis"] == "UCoordinate" and grid[1]["axis"] == "VCoordinate"
for g in setup["groups"]:
    for d in g["datasets"]:
        assert f[d["path"]].shape == (nu, nv), d["path"]
v = setup["specimens"][0]["plateGeometry"]["material"]["longitudinalWave"]["nominalVelocity"]

path = {(g["id"], d["id"]): d["path"] for g in setup["groups"] for d in g["datasets"]}
echo_peak, echo_time, bw_peak, bw_time, status = (f[path[(0, i)]][()] for i in range(5))
g_time, g_status = f[path[(1, 0)]][()], f[path[(1, 1)]][()]


def nearest(x):
    # The writer rounds halves away from zero (Rust's round), not to even as Python does.
    return int(np.floor(x + 0.5))


def cell(row):
    u, w = nearest(float(row["x_mm"]) / 1e3 / res), nearest(float(row["y_mm"]) / 1e3 / res)
    return (u, w) if 0 <= u < nu and 0 <= w < nv else None


def num(s):
    return float(s) if s != "" else None


def rank(r):
    a = num(r["indication_amplitude_percent"])
    return (r["coupling_lost"] != "true", -1.0 if a is None else a, -float(r["back_wall_percent"]))


kept = {}
rows = list(csv.DictReader(open(f"{run}/scans.csv")))
for r in rows:
    c = cell(r)
    if c is not None and (c not in kept or rank(r) > rank(kept[c])):
        kept[c] = r
checked = 0
for c, r in kept.items():
    if r["coupling_lost"] == "true":
        assert status[c] == 8, (c, status[c])
        continue
    assert status[c] == 1, (c, status[c])
    a, d, t = num(r["indication_amplitude_percent"]), num(r["indication_depth_mm"]), num(r["thickness_mm"])
    close = lambda x, y: abs(float(x) - float(y)) <= 1e-6 * max(1.0, abs(float(y)))
    assert close(bw_peak[c], float(r["back_wall_percent"]) / 100), (c, bw_peak[c], r)
    assert close(echo_peak[c], 0 if a is None else a / 100), (c, echo_peak[c], r)
    assert close(echo_time[c], 0 if d is None else 2 * d / 1e3 / v), (c, echo_time[c], r)
    assert close(bw_time[c], 0 if t is None else 2 * t / 1e3 / v), (c, bw_time[c], r)
    checked += 1
assert np.count_nonzero(status) == len(kept), (np.count_nonzero(status), len(kept))

gauges = [r for r in csv.DictReader(open(f"{run}/gauges.csv")) if r["thickness_mm"] != ""]
for r in gauges:
    c = cell(r)
    assert g_status[c] == 1
    assert abs(g_time[c] - 2 * float(r["thickness_mm"]) / 1e3 / v) <= 1e-6 * g_time[c], (c, r)
assert np.count_nonzero(g_status) == len(gauges)
print(f"{run}/results.nde: Properties and Setup valid (4.3.0); {checked} cells of {len(rows)} "
      f"samples and {len(gauges)} gauges equal the CSVs; grid {nu} x {nv} at {res * 1e3:.1f} mm")
