"""travsim in ~30 lines: terrain -> campaign -> MLP -> maps -> path -> replay -> PNG.

    PYTHONPATH=build/python /usr/bin/python3 examples/quickstart.py [OUT_DIR] [--small]
"""
import pathlib
import sys

import numpy as np

import travsim

out = pathlib.Path(next((a for a in sys.argv[1:] if not a.startswith("--")), "out/quickstart"))
small = "--small" in sys.argv  # the test's size: seconds, not minutes
out.mkdir(parents=True, exist_ok=True)

terrain = travsim.generate_terrain("mixed", (8, 8) if small else (20, 20), seed=1)
travsim.save_terrain(terrain, str(out / "terrain.tif"))
print(f"terrain: {terrain}, heights {np.nanmin(terrain.heights):.2f} to {np.nanmax(terrain.heights):.2f} m")

done = travsim.campaign("asguard", str(out / "terrain.tif"), str(out / "campaign"), trials=150 if small else 300,
                        seed=1, threads=2, approach_m=0.3,
                        progress=lambda p: print(f"\r{p['done']}/{p['total']} trials", end="", flush=True))
print(f"\ncampaign: {done['outcomes']}")

model = travsim.train(str(out / "campaign"), kind="mlp", repeats=5)
print("model:", {k: round(v[0], 3) for k, v in model.evaluation.items()})
maps = travsim.maps(model, terrain)  # 8 x rows x cols, bands N, NE, ..., NW

goal = (terrain.width_m - 1.0, terrain.height_m - 1.0)
route = travsim.plan(maps, (1.0, 1.0), goal, terrain_height_m=terrain.height_m, min_p=0.5)
if route["found"]:
    print(f"path: {len(route['tiles'])} tiles, {route['length_m']:.1f} m, P(success) {route['success_probability']:.2f}")
    print("replay:", travsim.replay("asguard", terrain, route["points_m"]))
else:
    print("no path:", route["why_not"])

image = travsim.render_scene("asguard", terrain, (1.0, 1.0, 0.8), width=320, height=240)
try:
    from PIL import Image  # optional
    Image.fromarray(image).save(out / "scene.png")
except ImportError:
    np.save(out / "scene.npy", image)
print(f"wrote {out}")
