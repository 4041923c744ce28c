"""The Python module against the CLI on the same inputs: same heights, features, trials and maps."""
import csv
import json
import math
import os
import signal

import numpy as np
import pytest

import travsim


def test_terrain_round_trip_equals_the_cli_geotiff(cli, scratch):
    cli("terrain", "generate", "--kind", "rough", "--size-m", "4,3", "--seed", "5", "-o", scratch / "cli.tif")
    from_cli = travsim.load_terrain(str(scratch / "cli.tif"))
    generated = travsim.generate_terrain("rough", (4, 3), seed=5)
    assert generated.heights.dtype == np.float32 and generated.heights.shape == (60, 80)
    assert np.array_equal(generated.heights, from_cli.heights)
    assert from_cli.resolution_m == 0.05 and from_cli.width_m == pytest.approx(4.0)
    travsim.save_terrain(generated, str(scratch / "py.tif"))
    assert np.array_equal(travsim.load_terrain(str(scratch / "py.tif")).heights, generated.heights)
    assert not generated.heights.flags.writeable  # a view of the terrain's own memory, read-only
    own = np.arange(20, dtype=np.float64).reshape(4, 5)
    own[1, 2] = np.nan
    t = travsim.terrain_from_heights(own, 0.1)
    assert np.array_equal(t.heights, own.astype(np.float32), equal_nan=True)
    assert travsim.georeference(t).geotransform == (0.0, 0.1, 0.0, 0.4, 0.0, -0.1)


def test_features_equal_features_csv_to_the_printed_digit(cli, scratch):
    t = travsim.generate_terrain("mixed", (6, 5), seed=2)
    travsim.save_terrain(t, str(scratch / "t.tif"))
    cli("terrain", "features", scratch / "t.tif", "--tile-m", "0.65", "--robot", "asguard", "-o", scratch / "f.csv")
    f = travsim.features(t, 0.65, robot="asguard", as_dataframe=False)
    with open(scratch / "f.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(f["dir"]) > 0

    def g(v):
        return "nan" if math.isnan(v) else "%.6g" % v

    for i, row in enumerate(rows):
        assert (int(row["row"]), int(row["col"]), row["dir"]) == (f["row"][i], f["col"][i], f["dir"][i])
        for name, value in row.items():
            if name in ("row", "col", "dir"):
                continue
            if name in ("x_m", "y_m"):
                assert value == "%.4f" % f[name][i], (i, name)
            elif name == "valid":
                assert int(value) == f["valid"][i]
            else:
                assert value == g(f[name][i]), (i, name, value, f[name][i])


def test_a_trial_from_python_equals_the_cli_trial_json(cli, scratch):
    t = travsim.generate_terrain("mixed", (6, 6), seed=4)
    travsim.save_terrain(t, str(scratch / "t.tif"))
    mine = travsim.trial("summit_xl", t, (4, 4), "NE", seed=3, approach_m=0.3)
    theirs = json.loads(cli("trial", "--robot", "summit_xl", "--terrain", scratch / "t.tif", "--tile", "4,4",
                            "--dir", "NE", "--seed", "3", "--approach-m", "0.3", "--json"))
    mine.pop("wall_s"), theirs.pop("wall_s")
    assert mine == theirs
    assert mine["outcome"] in ("success", "stuck", "tipped", "off_map", "sim_error")


def test_maps_equal_the_cli_maps_tif_and_predict_agrees(cli, scratch):
    t = travsim.generate_terrain("mixed", (6, 6), seed=6)
    travsim.save_terrain(t, str(scratch / "t.tif"))
    summary = travsim.campaign("summit_xl", str(scratch / "t.tif"), str(scratch / "c"), trials=60, seed=1, threads=2)
    assert summary["done"] == 60
    cli("train", "--data", scratch / "c", "--model", "tree", "--repeats", "2", "-o", scratch / "tree.json")
    cli("map", "--model", scratch / "tree.json", "--terrain", scratch / "t.tif", "-o", scratch / "maps.tif")
    model = travsim.load_model(str(scratch / "tree.json"))
    mine = travsim.maps(model, t)
    theirs = travsim.load_maps(str(scratch / "maps.tif"))
    assert mine.shape == theirs.shape == (8, 9, 9)
    assert np.array_equal(mine, theirs, equal_nan=True)
    f = travsim.features(t, 0.65, robot="summit_xl", as_dataframe=False)
    p = model.predict(f)
    mapped = [(p[k], mine[travsim.DIRECTIONS.index(f["dir"][k]), f["row"][k], f["col"][k]]) for k in range(len(p))]
    known = [(a, b) for a, b in mapped if not math.isnan(b)]  # maps leave unplaceable transitions unknown
    assert len(known) > 100
    assert all(a == pytest.approx(b, abs=1e-6) for a, b in known)
    # The labelled camera frames of these maps, read by the example loader.
    cli("render", "dataset", "--robot", "summit_xl", "--terrain", scratch / "t.tif", "--maps", scratch / "maps.tif",
        "--frames", "2", "--width", "64", "--height", "48", "-o", scratch / "ds")
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "dataset_loader", os.path.join(os.path.dirname(__file__), "..", "..", "examples", "dataset_loader.py"))
    loader = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(loader)
    frames = loader.TravsimFrames(str(scratch / "ds"))
    sample = frames[1]
    assert len(frames) == 2 and sample["rgb"].shape == (48, 64, 3) and sample["trav"].shape == (48, 64)
    assert set(np.unique(sample["trav"])) <= {1, 2, 3, 4, 5}
    assert ((sample["trav"] == 4) == (sample["depth_m"] == 0)).all()
    route = travsim.plan(mine, (1.0, 1.0), (5.0, 5.0), terrain_height_m=t.height_m, min_p=0.0)
    assert route["found"] and route["tiles"][0] != route["tiles"][-1]
    assert route["success_probability"] == pytest.approx(np.prod(route["edge_p"]))
    # One transition per edge, leaving each tile of the path but the goal.
    assert [e["p"] for e in route["transitions"]] == route["edge_p"]
    assert [(e["row"], e["col"]) for e in route["transitions"]] == route["tiles"][:-1]


def test_bad_input_raises_value_errors_with_the_library_message(scratch):
    with pytest.raises(ValueError, match="missing.tif"):
        travsim.load_terrain(str(scratch / "missing.tif"))
    with pytest.raises(ValueError, match="nope"):
        travsim.generate_terrain("nope")
    with pytest.raises(ValueError, match="unknown parameter 'slope'"):
        travsim.generate_terrain("ramp", slope=3)
    with pytest.raises(ValueError, match="2-D"):
        travsim.terrain_from_heights(np.zeros(5), 0.1)
    t = travsim.generate_terrain("flat", (3, 3))
    with pytest.raises(ValueError, match="outside"):
        travsim.trial("summit_xl", t, (40, 40), "E")
    with pytest.raises(ValueError, match="unknown robot"):
        travsim.trial("no_such_robot", t, (1, 1), "E")
    with pytest.raises(ValueError):
        travsim.maps(travsim.load_model(str(scratch / "none.json")), t)
    wall = np.ones((8, 4, 4), dtype=np.float32)  # column 2 can be neither entered nor left
    wall[:, :, 2] = 0
    for d in ("NE", "E", "SE"):
        wall[travsim.DIRECTIONS.index(d), :, 1] = 0
    for d in ("NW", "W", "SW"):
        wall[travsim.DIRECTIONS.index(d), :, 3] = 0
    with pytest.raises(travsim.NoPathError):
        travsim.plan_or_raise(wall, (0.3, 0.3), (2.3, 2.3), terrain_height_m=2.6)
    with pytest.raises(ValueError, match="outside"):
        travsim.plan(np.full((8, 4, 4), 2.0, dtype=np.float32), (0.3, 0.3), (2.2, 2.2), terrain_height_m=2.6)


def test_campaign_calls_back_and_ctrl_c_leaves_a_resumable_store(cli, scratch):
    t = travsim.generate_terrain("rough", (8, 8), seed=3)
    travsim.save_terrain(t, str(scratch / "t.tif"))
    calls = []

    def progress(p):
        calls.append(p["done"])
        if p["done"] >= 20:
            os.kill(os.getpid(), signal.SIGINT)  # as a user's Ctrl-C

    with pytest.raises(KeyboardInterrupt, match="resume=True completes it"):
        travsim.campaign("summit_xl", str(scratch / "t.tif"), str(scratch / "c"), trials=300, seed=2, threads=2,
                         progress=progress)
    assert calls and calls == sorted(calls)
    done = calls[-1]
    assert 20 <= done < 300
    summary = travsim.campaign("summit_xl", str(scratch / "t.tif"), str(scratch / "c"), trials=300, seed=2,
                               threads=2, resume=True)
    assert summary["done"] == 300
    with open(scratch / "c" / "trials.csv") as fh:
        ids = [int(r["id"]) for r in csv.DictReader(fh)]
    assert sorted(ids) == list(range(300))  # every planned trial exactly once
    # The same campaign from the CLI in one go gives the same outcomes.
    cli("campaign", "--robot", "summit_xl", "--terrain", scratch / "t.tif", "--trials", "300", "--seed", "2",
        "--threads", "2", "-o", scratch / "cli")
    with open(scratch / "c" / "trials.csv") as a, open(scratch / "cli" / "trials.csv") as b:
        key = lambda r: (int(r["id"]), r["outcome"], r["seed"])  # noqa: E731
        assert sorted(map(key, csv.DictReader(a))) == sorted(map(key, csv.DictReader(b)))


def test_render_scene_is_an_rgb_image():
    t = travsim.generate_terrain("flat", (4, 4))
    img = travsim.render_scene("tradr", t, (2.0, 2.0, 0.0), width=160, height=120)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 5


def test_the_quickstart_example_runs(scratch):
    import subprocess
    import sys

    example = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "quickstart.py")
    done = subprocess.run([sys.executable, example, str(scratch / "q"), "--small"], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert "campaign:" in done.stdout and "model:" in done.stdout and ("path:" in done.stdout or "no path:" in done.stdout)
    assert (scratch / "q" / "campaign" / "trials.csv").exists()


def test_settle_envelope_and_patches_from_python(cli, scratch):
    t = travsim.generate_terrain("ramp", (4, 4), slope_deg=15, at_m=1.0)
    travsim.save_terrain(t, str(scratch / "t.tif"))
    poses = travsim.settle("summit_xl", str(scratch / "t.tif"), str(scratch / "poses.tif"), stride_m=1.0,
                           method="quasi-static")
    cli("settle", "--robot", "summit_xl", "--terrain", scratch / "t.tif", "--stride-m", "1.0", "--method", "quasi-static",
        "-o", scratch / "cli_poses.tif")
    with open(scratch / "cli_poses.csv") as fh:
        theirs = list(csv.DictReader(fh))
    assert len(theirs) == len(poses["roll_rad"]) > 4
    pitch_col = next(k for k in theirs[0] if k.startswith("pitch"))
    scale = math.pi / 180 if pitch_col.endswith("deg") else 1.0
    assert [float(r[pitch_col]) * scale for r in theirs] == pytest.approx(list(poses["pitch_rad"]), abs=1e-5)
    travsim.campaign("summit_xl", str(scratch / "t.tif"), str(scratch / "c"), trials=12, seed=1)
    n = travsim.patches(t, str(scratch / "c"), str(scratch / "p"), size_m=(1.0, 1.0), resolution_m=0.1)
    x, labels = travsim.load_patches(str(scratch / "p"))
    assert n == 12 and x.shape == (12, 10, 10) and x.dtype == np.float32
    assert set(labels["success"]) <= {"0", "1"}
    with pytest.raises(ValueError, match="method"):
        travsim.settle("summit_xl", str(scratch / "t.tif"), str(scratch / "x.tif"), method="magic")


def test_the_cnn_example_runs_or_says_why_not(scratch):
    import subprocess
    import sys

    example = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "patches_cnn.py")
    done = subprocess.run([sys.executable, example, str(scratch / "cnn"), "--small"], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    try:
        import torch  # noqa: F401
    except ImportError:
        assert "PyTorch is not installed" in done.stdout
        pytest.skip("python3-torch is not installed (scripts/setup-deps.sh --with-torch): the CNN example skipped")
    assert "MLP accuracy" in done.stdout and "CNN accuracy" in done.stdout, done.stdout


def test_a_real_dsm_keeps_its_crs_geotransform_and_nodata(cli):
    path = os.path.join(os.path.dirname(__file__), "..", "data", "real", "urban_dsm_1m.tif")
    info = json.loads(cli("terrain", "info", "--json", path))
    t = travsim.load_terrain(path)
    g = travsim.georeference(t)
    assert t.crs == info["crs"] and "Krovak" in t.crs and g.crs_wkt.startswith(("PROJCRS", "PROJCS"))
    assert list(g.geotransform) == info["geotransform"] and (t.rows, t.cols) == (info["rows"], info["cols"])
    h = t.heights
    assert np.isnan(h).mean() == pytest.approx(info["nan_fraction"], abs=1e-12)
    assert float(np.nanmin(h)) == info["min_m"] and float(np.nanmax(h)) == info["max_m"]
