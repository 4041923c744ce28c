"""A PyTorch Dataset over `travsim render dataset` output (frames.jsonl), in ten lines.

    PYTHONPATH=build/python /usr/bin/python3 examples/dataset_loader.py DS_DIR
PNGs are read with GDAL's Python bindings (python3-gdal, which gdal-bin brings); torch is optional.
"""
import json
import os
import sys

import numpy as np
from osgeo import gdal


class TravsimFrames:  # subclass torch.utils.data.Dataset when torch is there: nothing else changes
    def __init__(self, root):
        self.root = root
        with open(os.path.join(root, "frames.jsonl")) as fh:
            self.frames = [json.loads(line) for line in fh]

    def __len__(self):
        return len(self.frames)

    def __getitem__(self, i):
        f, read = self.frames[i], lambda key: gdal.Open(os.path.join(self.root, self.frames[i][key])).ReadAsArray()
        rgb = np.moveaxis(read("rgb"), 0, -1)  # H x W x 3 uint8
        return {"rgb": rgb, "depth_m": read("depth").astype(np.float32) / 1000.0, "trav": read("trav"),
                "trav_prob": read("trav_prob"), "K": f["intrinsics"], "camera_to_world": np.array(f["camera_to_world"])}


if __name__ == "__main__":
    frames = TravsimFrames(sys.argv[1] if len(sys.argv) > 1 else "out/dataset")
    sample = frames[0]
    print(len(frames), "frames;", {k: getattr(v, "shape", v) for k, v in sample.items()})
    print("classes in frame 0:", dict(zip(*np.unique(sample["trav"], return_counts=True))))
