"""A mosaic of `travsim render dataset` frames: RGB | traversability classes | depth, one row a frame.

    /usr/bin/python3 examples/dataset_mosaic.py DS_DIR OUT.png [FRAME ...]
"""
import json
import os
import sys

import numpy as np
from osgeo import gdal

root, out = sys.argv[1], sys.argv[2]
wanted = [int(a) for a in sys.argv[3:]] or [0, 1, 2]
with open(os.path.join(root, "dataset.json")) as fh:
    palette = {c["id"]: c.get("rgb", [0, 0, 0]) for c in json.load(fh)["classes"]}
with open(os.path.join(root, "frames.jsonl")) as fh:
    frames = [json.loads(line) for line in fh]
rows = []
for i in wanted:
    f = frames[i]
    read = lambda key: gdal.Open(os.path.join(root, f[key])).ReadAsArray()  # noqa: E731
    rgb = np.moveaxis(read("rgb"), 0, -1)
    trav = read("trav")
    classes = np.zeros_like(rgb)
    for cid, colour in palette.items():
        classes[trav == cid] = colour
    depth = read("depth").astype(np.float64)
    seen = depth > 0
    grey = np.zeros(depth.shape)
    if seen.any():
        grey[seen] = 255 * (1 - (depth[seen] - depth[seen].min()) / max(1e-9, np.ptp(depth[seen])))  # near = white
    depth_rgb = np.repeat(grey[..., None], 3, axis=2).astype(np.uint8)
    rows.append(np.concatenate([rgb, classes, depth_rgb], axis=1))
mosaic = np.concatenate(rows, axis=0)
ds = gdal.GetDriverByName("MEM").Create("", mosaic.shape[1], mosaic.shape[0], 3, gdal.GDT_Byte)
for b in range(3):
    ds.GetRasterBand(b + 1).WriteArray(mosaic[..., b])
gdal.GetDriverByName("PNG").CreateCopy(out, ds)
print(f"wrote {out}: {len(wanted)} frames, {mosaic.shape[1]} x {mosaic.shape[0]}")
