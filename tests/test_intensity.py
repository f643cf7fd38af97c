"""Scanner intensity: the simulator's effects, their calibration, and marks that are not paint."""

from __future__ import annotations

from functools import lru_cache

import geopandas as gpd
import numpy as np
import pytest
import shapely

from hdgis.annotate.scene import sample_synthetic, simulate_scan, street_scene
from hdgis.errors import InputError
from hdgis.simulate import IntensityModel, run_simulation
from hdgis.simulate.intensity import channel_gains, intensity_model
from hdgis.transfer import calibrate_intensity, transfer_labels
from test_simulate import BASE, CRS, E0, LENGTH, N0, _strip, street_layers

ROAD = (11, 1)  # driving, parking: asphalt
CENTRE, CURB = (-0.075, 0.075), (-5.8, -5.65)  # a painted centre line and a kerb drawn as a mark


def _marked_street() -> dict[str, gpd.GeoDataFrame]:
    layers = street_layers(building=False)
    rows = [{"RoadID": "1", "LaneID": 0, "Type": "solid",
             "geometry": shapely.affinity.translate(_strip(0, LENGTH, *CENTRE), E0, N0)},
            {"RoadID": "1", "LaneID": -2, "Type": "curb",
             "geometry": shapely.affinity.translate(_strip(0, LENGTH, *CURB), E0, N0)}]
    layers["RoadMark"] = gpd.GeoDataFrame(rows, geometry="geometry", crs=CRS)
    return layers


@lru_cache(maxsize=8)
def _scan(**changes):
    model = IntensityModel().replace(**changes)
    config = BASE.replace(max_length=60.0, terrain_margin=5.0, clutter_density=0.0, intensity=model)
    return run_simulation(_marked_street(), config)


def _calibrated(sim):
    d = sim.cloud.dims
    ground = np.isin(d["truth"], ROAD)
    return calibrate_intensity(sim.cloud.xyz, d["intensity"], ground, d["gps_time"], d["user_data"], d["truth"])


def _in_band(sim, band):
    y = sim.cloud.xyz[:, 1] - N0
    return (sim.cloud.dims["truth"] == 0) & (y > band[0] + 0.02) & (y < band[1] - 0.02)


def test_the_range_decay_fitted_on_a_simulated_scan_is_the_configured_one():
    # incidence fall-off off: on the road, the profile is then the range decay alone
    for decay in (40.0, 20.0):
        _, fit = _calibrated(_scan(range_decay=decay, incidence=0.0))
        assert fit.track == "estimated"
        assert fit.decay_length == pytest.approx(decay, rel=0.12)


def test_speckle_and_channel_gains_are_in_the_simulated_scan():
    plain, gained = _scan(speckle=0.05), _scan(speckle=0.05, channel_gain=0.3)
    # same geometry (gains change what is recorded, not what is seen): ratio = channel gain
    assert np.array_equal(plain.returns.beam, gained.returns.beam)
    road = np.isin(plain.returns.class_id, ROAD) & (plain.returns.intensity > 200)
    ratio = gained.returns.intensity[road] / plain.returns.intensity[road]
    beam = plain.returns.beam[road]
    expected = channel_gains(IntensityModel(channel_gain=0.3), BASE.beams, BASE.seed)
    assert np.allclose(ratio, expected[beam], rtol=0.01)
    assert expected.max() / expected.min() > 1.3
    # speckle: the road's spread left after calibration follows the setting
    # (the speckle is uniform in log: a robust sigma 1.28 x its standard deviation)
    spread = {s: _calibrated(_scan(speckle=s))[1].spread for s in (0.05, 0.2)}
    assert spread[0.2] == pytest.approx(1.28 * 0.2, rel=0.2)
    assert spread[0.05] < 0.5 * spread[0.2]


def test_worn_paint_and_unpainted_curb_marks_are_in_the_simulated_scan():
    sim = _scan(worn_fraction=0.3, unpainted_marks=True)
    calibrated, _ = _calibrated(sim)
    road = np.median(calibrated[np.isin(sim.cloud.dims["truth"], ROAD)])
    paint = calibrated[_in_band(sim, CENTRE)] / road
    fresh = np.median(paint[paint > 3])
    # worn patches keep a fifth of paint's extra brightness: about 1.9 x asphalt, fresh about 5 x
    worn = (paint < (1 + fresh) / 2).mean()
    assert worn == pytest.approx(0.3, abs=0.1)
    curb = np.median(calibrated[_in_band(sim, CURB)]) / road
    assert curb < 0.5 * fresh and curb == pytest.approx(0.28 / 0.12, rel=0.3)  # concrete
    painted = _scan()
    calibrated, _ = _calibrated(painted)
    road = np.median(calibrated[np.isin(painted.cloud.dims["truth"], ROAD)])
    assert np.median(calibrated[_in_band(painted, CURB)]) / road > 3  # basic model: every mark is paint


def test_calibration_recovers_a_known_decay_and_channel_gains():
    rng = np.random.default_rng(4)
    n = 200_000
    t = np.sort(rng.uniform(0, 20, n))  # 20 s along x at 8 m/s
    channel = rng.integers(0, 8, n)
    d = rng.uniform(3, 45, n)  # every channel sees the ground at every distance
    a = rng.uniform(0, 2 * np.pi, n)
    xyz = np.column_stack([8 * t + d * np.cos(a), d * np.sin(a), np.zeros(n)])
    gains = np.linspace(0.7, 1.3, 8)
    raw = 30000 * np.exp(-d / 35.0) * gains[channel] * np.exp(rng.normal(0, 0.2, n))
    calibrated, fit = calibrate_intensity(xyz, raw, gps_time=t, channel=channel)
    assert fit.decay_length == pytest.approx(35.0, rel=0.05)
    assert np.allclose(fit.channel_gain / np.median(fit.channel_gain), gains / np.median(gains), rtol=0.03)
    # what is left is the 0.2 speckle; the raw spread was twice that
    assert np.std(np.log(calibrated)) == pytest.approx(0.2, abs=0.02)
    assert np.median(calibrated) == pytest.approx(np.median(raw), rel=0.02)
    # without a time there is no track: no decay, the channels still calibrated
    _, flat = calibrate_intensity(xyz, raw, channel=channel)
    assert flat.track == "none" and np.isnan(flat.decay_length)


@lru_cache(maxsize=1)
def _street():
    scene = street_scene(length=60.0, seed=5)
    return scene, sample_synthetic(scene, density=50, seed=1), simulate_scan(scene, density=150, noise=0.02, seed=2)


def _mark_recall(out, truth, inside):
    sel = (truth == 0) & inside
    return float((out.dims["class_id"][sel] == 0).mean())


def test_curb_marks_and_worn_paint_are_labelled_from_the_map_where_their_echo_is_dull():
    scene, synthetic, scan = _street()
    truth = scan.dims["truth"]
    marks = scene.layers["RoadMark"].copy()
    long = np.flatnonzero(marks.geometry.area.to_numpy() > 1.0)
    curb, worn = long[0], long[1]
    marks.loc[marks.index[curb], "Type"] = "curb"
    layers = dict(scene.layers, RoadMark=marks)
    xy = scan.xyz[:, :2]
    in_curb = shapely.contains_xy(marks.geometry.iloc[curb], xy[:, 0], xy[:, 1])
    in_worn = shapely.contains_xy(marks.geometry.iloc[worn], xy[:, 0], xy[:, 1])
    rng = np.random.default_rng(3)
    intensity = scan.dims["intensity"].astype(float)
    road_level = np.median(intensity[truth == 11])
    # the kerb is as dull as the road; the worn line a third brighter; the other marks bright
    intensity[(truth == 0) & in_curb] = rng.normal(road_level, 300, ((truth == 0) & in_curb).sum())
    intensity[(truth == 0) & in_worn] = rng.normal(1.35 * road_level, 300, ((truth == 0) & in_worn).sum())
    dims = dict(scan.dims, intensity=np.clip(intensity, 0, 65535).astype(np.uint16))
    details: dict = {}
    out = transfer_labels(type(scan)(scan.xyz, dims, scan.crs), synthetic, layers, details=details)
    assert details["intensity"].track == "none"  # this scan has no gps_time: no track, no decay
    assert _mark_recall(out, truth, in_curb) > 0.95
    assert _mark_recall(out, truth, in_worn) > 0.9
    # the other (bright) marks' edges are still decided by intensity
    others = [i for i in range(len(marks)) if i not in (curb, worn)]
    near = shapely.contains_xy(shapely.union_all(marks.geometry.iloc[others].values).buffer(0.3), xy[:, 0], xy[:, 1])
    pred = out.dims["class_id"] == 0
    assert (pred & (truth == 0) & near).sum() / ((pred | (truth == 0)) & near).sum() > 0.9


def test_intensity_settings_are_validated():
    with pytest.raises(InputError, match="range_decay"):
        IntensityModel(range_decay=0)
    with pytest.raises(InputError, match="channel_gain"):
        intensity_model("realistic", channel_gain=1.5)
    with pytest.raises(InputError, match="intensity model"):
        intensity_model("photoreal")


def test_the_catalog_says_which_marks_are_no_paint():
    from hdgis.catalog import load_catalog, parse_catalog

    catalog = load_catalog()
    assert catalog.painted("RoadMark", ["solid", "CURB", "grass", "botts dots"]).tolist() == [True, False, False, True]
    assert catalog.classify("RoadMark", ["curb"]).tolist() == [catalog.by_name["roadmark"].id]
    text = '[[class]]\nid = 0\nname = "m"\nasprs = 64\ncolor = "#ffffff"\n' \
           '[[rule]]\nlayer = "RoadMark"\ntype = "*"\nclass = "m"\npainted = "no"\n'
    with pytest.raises(InputError, match="painted must be true or false"):
        parse_catalog(text)


def test_cli_presets_and_overrides_reach_the_simulator(tmp_path, monkeypatch):
    from click.testing import CliRunner

    import hdgis.simulate
    from hdgis.cli.main import cli

    seen = {}

    def capture(map_path, config, catalog):
        seen["config"] = config
        raise InputError("captured")

    monkeypatch.setattr(hdgis.simulate, "run_simulation", capture)
    xodr = tmp_path / "m.xodr"
    xodr.write_text("<OpenDRIVE/>")
    args = ["simulate", str(xodr), "-o", str(tmp_path / "s.laz"), "--intensity-model", "realistic",
            "--worn-paint", "0.35", "--painted-marks"]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2 and "captured" in result.output
    assert seen["config"].intensity == intensity_model("realistic", worn_fraction=0.35, unpainted_marks=False)
    CliRunner().invoke(cli, args[:4])
    assert seen["config"].intensity == IntensityModel()  # the default: scans as before
    bad = CliRunner().invoke(cli, args[:4] + ["--channel-gain", "2"])
    assert bad.exit_code == 2 and "channel-gain" in bad.output
