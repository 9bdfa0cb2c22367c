"""The pipeline: config files, sources, one run with metrics, output files."""

from __future__ import annotations

import bz2
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from _shared_data import RADISH, require_data
from fusion_slam import SlamConfig
from fusion_slam.eval import evaluate_relations, read_relations
from fusion_slam.io import read_carmen, read_tum
from fusion_slam.pipeline import (
    InputError,
    build_config,
    load_config_file,
    open_source,
    run_pipeline,
)
from fusion_slam.pipeline.metrics import relations_within
from fusion_slam.pipeline.outputs import write_outputs
from fusion_slam.pipeline.report import mean_std, run_rows

DATA = RADISH
INTEL = DATA / "intel.clf.bz2"
INTEL_RELATIONS = DATA / "intel.relations"
EXCERPT_SCANS = 500
SUMMARY_KEYS = (
    "input",
    "method",
    "particles",
    "scans",
    "processed_scans",
    "wall_time_s",
    "ms_per_processed_scan",
    "peak_rss_mb",
)
"""Keys every summary.json has."""


def _require(path: Path) -> Path:
    return require_data(path)


def cut_carmen_log(source: Path, target: Path, scans: int) -> Path:
    """Copies the lines of a (bzip2) CARMEN log up to its ``scans``-th FLASER line."""
    seen = 0
    with bz2.open(source, "rt") as log, open(target, "w") as out:
        for line in log:
            if line.startswith("FLASER"):
                if seen == scans:
                    break
                seen += 1
            out.write(line)
    return target


def relations_inside(relations: Path, log: Path, target: Path) -> Path:
    """Writes the relations whose two times lie within the log's scan stamps."""
    stamps = read_carmen(log).scan_stamps()
    lo, hi = stamps.min(), stamps.max()
    kept = []
    for line in relations.read_text().splitlines():
        fields = line.split()
        if fields and not line.startswith("#"):
            t1, t2 = float(fields[0]), float(fields[1])
            if lo <= t1 <= hi and lo <= t2 <= hi:
                kept.append(line)
    target.write_text("\n".join(kept) + "\n")
    return target


@pytest.fixture(scope="session")
def intel_excerpt(tmp_path_factory) -> tuple[Path, Path]:
    """The first 500 scans of intel and the relations among them."""
    root = tmp_path_factory.mktemp("intel")
    log = cut_carmen_log(_require(INTEL), root / "intel_head.clf", EXCERPT_SCANS)
    return log, relations_inside(_require(INTEL_RELATIONS), log, root / "intel_head.relations")


# -- configuration files ---------------------------------------------------------------------


def test_config_file_styles(tmp_path):
    slam = tmp_path / "slam.yaml"
    slam.write_text("particles: 12\nlinear_update: 0.4\nmethod: gmapping\n")
    assert load_config_file(slam) == (
        "slam",
        {"particles": 12, "linear_update": 0.4, "method": "gmapping"},
    )
    gm = tmp_path / "gm.yaml"
    gm.write_text("particles: 12\nlinearUpdate: 0.4\nsrr: 0.2\n")
    assert load_config_file(gm)[0] == "gmapping"
    ros2 = tmp_path / "ros2.yaml"
    ros2.write_text("slam_gmapping:\n  ros__parameters:\n    delta: 0.1\n    particles: 8\n")
    assert load_config_file(ros2) == ("gmapping", {"delta": 0.1, "particles": 8})
    keyed = tmp_path / "keyed.yaml"
    keyed.write_text("fusion_slam:\n  resolution: 0.1\n")
    assert load_config_file(keyed) == ("slam", {"resolution": 0.1})


def test_config_file_reads_exponent_floats_without_a_dot(tmp_path):
    # YAML 1.2 (ROS 2's parameter files): 1e-1 is a number; PyYAML's YAML 1.1 says string.
    f = tmp_path / "exp.yaml"
    f.write_text("linear_update: 1e-1\nresolution: 5E-2\nscore_sigma: .5e-1\n")
    assert load_config_file(f) == (
        "slam",
        {"linear_update": 0.1, "resolution": 0.05, "score_sigma": 0.05},
    )
    assert build_config(config_file=f).linear_update == 0.1


def test_config_file_path_the_os_refuses_is_an_input_error():
    # open() raises a bare ValueError for a NUL in the path; the user sees one line naming it
    with pytest.raises(InputError, match="null"):
        build_config(config_file="bad\0name.yaml")


def test_config_file_refuses_a_key_given_twice(tmp_path):
    # PyYAML would keep the last value silently; a config file's second `particles:` is more
    # likely a mistake than an override.
    f = tmp_path / "twice.yaml"
    f.write_text("particles: 20\nlinear_update: 0.4\nparticles: 40\n")
    with pytest.raises(
        InputError, match=r"duplicate key 'particles' \(line 3; first given on line 1\)"
    ):
        load_config_file(f)
    nested = tmp_path / "nested.yaml"
    nested.write_text("slam_gmapping:\n  ros__parameters:\n    delta: 0.1\n    delta: 0.2\n")
    with pytest.raises(InputError, match="duplicate key 'delta'"):
        load_config_file(nested)
    # YAML merge keys may still be overridden by the mapping's own keys.
    merged = tmp_path / "merged.yaml"
    merged.write_text("fusion_slam:\n  <<: {particles: 8, seed: 3}\n  particles: 12\n")
    assert load_config_file(merged) == ("slam", {"particles": 12, "seed": 3})


def test_build_config_precedence(tmp_path):
    gm = tmp_path / "gm.yaml"
    gm.write_text("particles: 12\nlinearUpdate: 0.4\nsrr: 0.2\n")
    config = build_config(config_file=gm)
    # slam_gmapping names set parameters, not the method: fusion unless asked otherwise.
    assert config == SlamConfig(method="fusion", particles=12, linear_update=0.4, alpha3=0.1**2)
    config = build_config(config_file=gm, method="rbpf", particles=3, seed=5)
    assert (config.method, config.particles, config.seed, config.linear_update) == (
        "rbpf",
        3,
        5,
        0.4,
    )
    slam = tmp_path / "slam.yaml"
    slam.write_text("method: gmapping\nparticles: 7\n")
    assert build_config(config_file=slam).method == "gmapping"
    assert build_config(config_file=slam, method="fusion").method == "fusion"
    improved = build_config(method="improved")
    assert improved.method == "fusion"
    assert not improved.fused_weight and not improved.fused_resampling
    assert build_config(overrides={"resolution": 0.1}).resolution == 0.1


@pytest.mark.parametrize(
    "text, message",
    [
        ("particles: 5\nlinearUpdate: 0.4\nlinear_update: 0.3\n", "mixes"),
        ("bogus: 1\n", "unknown"),
        # a typo beside SlamConfig names is a typo, not a mix of the two styles
        ("particles: 10\nfoo: 1\n", r"unknown parameter names \(neither .*\): \['foo'\]$"),
        ("fusion_slam:\n  linearUpdate: 1\n", "not SlamConfig fields"),
        ("slam_gmapping:\n  linear_update: 1\n", "not slam_gmapping parameters"),
        ("fusion_slam: {}\nother: 1\n", "no other top-level key"),
        ("- 1\n- 2\n", "mapping"),
        ("particles: [1\n", "not valid YAML"),
        ("particles: -3\n", "particles"),
        ("resampler: sideways\n", "resampler"),
    ],
)
def test_bad_config_files(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(InputError, match=message) as info:
        build_config(config_file=path)
    assert "\n" not in str(info.value)


def test_bad_parameters():
    with pytest.raises(InputError, match="unknown method"):
        build_config(method="kalman")
    with pytest.raises(InputError, match="unknown SlamConfig parameter"):
        build_config(overrides={"nonsense": 1})
    with pytest.raises(InputError, match="config file not found"):
        build_config(config_file="/nonexistent/config.yaml")


# -- sources ---------------------------------------------------------------------------------


def test_source_errors(tmp_path):
    with pytest.raises(InputError, match="input not found"):
        open_source(str(tmp_path / "missing.clf"))
    junk = tmp_path / "junk.clf"
    junk.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(InputError, match="not a CARMEN log"):
        open_source(str(junk))
    bad = tmp_path / "bad.clf"
    bad.write_text("FLASER 3 1.0 2.0\n")
    with pytest.raises(InputError, match="malformed FLASER"):
        open_source(str(bad))


def test_simulator_options_on_a_log_are_flagged(intel_excerpt):
    log, _ = intel_excerpt
    with pytest.warns(UserWarning, match="duration and route only apply to sim"):
        open_source(str(log), duration=10.0, route="loop")
    with pytest.warns(UserWarning, match="duration only applies to sim"):
        open_source(str(log), duration=10.0)
    with pytest.warns(UserWarning, match="scan_topic and base_frame only apply to bag inputs"):
        open_source(str(log), scan_topic="/scan", base_frame="base_link")
    with pytest.warns(UserWarning, match="odom_topic only applies to bag inputs"):
        open_source("sim:turtlebot3_world", odom_topic="/odom", duration=1.0)


def test_carmen_source_keeps_recorded_stamps(intel_excerpt):
    log, _ = intel_excerpt
    source = open_source(str(log))
    assert source.kind == "carmen" and len(source.scans) == EXCERPT_SCANS
    assert source.truth is None and source.true_grid_at is None
    assert np.any(np.diff(source.stamps) < 0)  # intel's jitter is kept for the outputs
    assert source.odometry.shape == (EXCERPT_SCANS, 4)


def test_relations_within():
    relations = read_relations(_require(INTEL_RELATIONS))
    lo, hi = relations.t1.min() + 100.0, relations.t1.min() + 400.0
    inside = relations_within(relations, np.array([lo, hi]))
    assert 0 < len(inside) < len(relations)
    assert np.all((inside.t1 >= lo - 0.1) & (inside.t2 <= hi + 0.1))


# -- a run and its outputs -------------------------------------------------------------------


@pytest.fixture(scope="module")
def excerpt_run(intel_excerpt):
    log, relations = intel_excerpt
    return run_pipeline(str(log), method="gmapping", particles=8, relations=relations)


def test_log_latency_is_estimated_unless_given(excerpt_run, intel_excerpt, tmp_path):
    # "auto": estimated from the log (intel's scans show none), and reported.
    e = excerpt_run.latency_estimate
    assert e is not None and excerpt_run.config.scan_latency == e.seconds
    assert e.pairs > 0 and e.lags.shape == e.disagreement.shape
    row = dict(run_rows(excerpt_run))["scan latency"]
    assert row.startswith(f"{e.seconds:.3f} s, estimated")  # 0.000 s when there is no clear one
    # Cached per source and settings: a second method on the same source reuses it.
    again = run_pipeline(excerpt_run.source, method="rbpf", particles=2)
    assert again.latency_estimate is e
    # Given: used as is, no estimate; --set scan_latency counts as given.
    log, _ = intel_excerpt
    given = run_pipeline(str(log), method="rbpf", particles=2, scan_latency=0.07)
    assert given.config.scan_latency == 0.07 and given.latency_estimate is None
    preset = run_pipeline(str(log), method="rbpf", particles=2, overrides={"scan_latency": 0.04})
    assert preset.config.scan_latency == 0.04 and preset.latency_estimate is None
    # An override wins over the explicit argument, and 0 counts as given.
    zero = run_pipeline(
        str(log), method="rbpf", particles=2, scan_latency=0.07, overrides={"scan_latency": 0.0}
    )
    assert zero.config.scan_latency == 0.0 and zero.latency_estimate is None
    # A config file's value is used under "auto", and loses to an explicit number.
    cfg = tmp_path / "latency.yaml"
    cfg.write_text("scan_latency: 0.0\nparticles: 2\n")
    from_file = run_pipeline(str(log), method="rbpf", config_file=cfg)
    assert from_file.config.scan_latency == 0.0 and from_file.latency_estimate is None
    beaten = run_pipeline(str(log), method="rbpf", config_file=cfg, scan_latency=0.03)
    assert beaten.config.scan_latency == 0.03
    with pytest.raises(InputError, match="scan latency"):
        run_pipeline(str(log), method="rbpf", particles=2, scan_latency="later")
    with pytest.warns(UserWarning, match="far above"):
        run_pipeline(str(log), method="rbpf", particles=2, scan_latency=5.0)


def test_run_on_log_excerpt(excerpt_run, intel_excerpt):
    log, relations_file = intel_excerpt
    r = excerpt_run
    assert r.scans == EXCERPT_SCANS and r.poses.shape == (EXCERPT_SCANS, 3)
    assert 0 < r.processed_scans < r.scans
    assert r.ms_per_processed_scan == pytest.approx(1e3 * r.wall_time_s / r.processed_scans)
    assert r.peak_rss_mb > 10
    assert r.map_accuracy is None and r.metrics.ate is None
    # The relations metric is the library's, on the recorded stamps.
    relations = read_relations(relations_file)
    expected = evaluate_relations(relations, r.stamps, r.poses, odometry=r.source.odometry)
    assert r.metrics.relations_used == len(relations) == r.metrics.relations_total
    assert r.metrics.relations.translational == expected.translational
    # The raw odometry baseline is the log's own odometry.
    raw = evaluate_relations(relations, r.stamps, r.source.scan_odometry)
    assert r.odometry_metrics.relations.translational.mean == pytest.approx(
        raw.translational.mean, abs=1e-9
    )
    summary = r.diagnostics.summary()
    assert summary["steps"] == r.scans and summary["processed"] == r.processed_scans


def test_outputs_parse(excerpt_run, tmp_path):
    files = write_outputs(excerpt_run, tmp_path)
    names = {p.name for p in files.values()}
    assert names == {
        "trajectory.tum",
        "odometry.tum",
        "corrected.clf",
        "map.pgm",
        "map.yaml",
        "map.png",
        "diagnostics.csv",
        "summary.json",
    }
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in (*SUMMARY_KEYS, "relations", "odometry_relations", "diagnostics", "config"):
        assert key in summary, key
    assert summary["method"] == "gmapping" and summary["particles"] == 8
    assert summary["scans"] == EXCERPT_SCANS
    estimate = excerpt_run.latency_estimate
    assert summary["scan_latency_s"] == summary["config"]["scan_latency"] == estimate.seconds
    assert summary["scan_latency_estimate"]["scan_pairs"] == estimate.pairs
    assert summary["relations"]["translational_m"]["mean"] == pytest.approx(
        excerpt_run.metrics.relations.translational.mean
    )
    stamps, poses = read_tum(tmp_path / "trajectory.tum")
    np.testing.assert_array_equal(stamps, excerpt_run.stamps)  # recorded, not monotone
    np.testing.assert_allclose(poses[:, :2], excerpt_run.poses[:, :2], atol=1e-8)
    corrected = read_carmen(tmp_path / "corrected.clf")
    np.testing.assert_allclose(
        corrected.scan_odometry()[:, :2], excerpt_run.poses[:, :2], atol=2e-6
    )
    meta = yaml.safe_load((tmp_path / "map.yaml").read_text())
    assert meta["image"] == "map.pgm" and meta["resolution"] == pytest.approx(0.05)
    header = (tmp_path / "map.pgm").read_bytes()[:2]
    assert header == b"P5"
    assert (tmp_path / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    diag = np.loadtxt(tmp_path / "diagnostics.csv", delimiter=",", skiprows=1)
    assert diag.shape[0] == EXCERPT_SCANS
    assert int(diag[:, 1].sum()) == excerpt_run.processed_scans


# -- the simulator ---------------------------------------------------------------------------

SIM_SECONDS = 20.0


@pytest.fixture(scope="module")
def sim_run():
    return run_pipeline(
        "sim:turtlebot3_house", method="fusion", particles=5, duration=SIM_SECONDS, seed=1
    )


def test_sim_run_has_ground_truth_metrics(sim_run, tmp_path):
    r = sim_run
    # The simulator stamps each scan when it is taken: latency 0 s, nothing estimated.
    assert r.config.scan_latency == 0.0 and r.latency_estimate is None
    assert r.source.kind == "sim" and r.source.truth is not None
    assert r.source.truth.shape == r.poses.shape
    assert r.source.stamps[-1] <= SIM_SECONDS + 1.0
    # The filter and the odometry start at the true pose.
    np.testing.assert_allclose(r.poses[0], r.source.truth[0], atol=1e-9)
    np.testing.assert_allclose(r.odometry[0], r.source.truth[0], atol=1e-9)
    assert r.metrics.ate is not None and r.odometry_metrics.ate is not None
    assert math.isfinite(r.metrics.ate.rmse) and r.metrics.ate.rmse < 0.5
    acc = r.map_accuracy
    assert acc is not None and acc.recall is not None
    assert 0.0 <= acc.precision <= 1.0 and acc.distance is not None
    assert r.true_grid is not None and r.true_grid.resolution == pytest.approx(0.05)
    files = write_outputs(r, tmp_path, figure=False)  # a 360° fan: no corrected.clf
    assert "truth" in files and "corrected" not in files
    summary = json.loads(files["summary"].read_text())
    for key in ("ate", "odometry_ate", "map_accuracy"):
        assert key in summary, key
    for key in ("precision", "recall", "f1", "mean_distance_m"):
        assert key in summary["map_accuracy"]


def test_unknown_world():
    with pytest.raises(InputError, match="unknown simulator world 'atlantis'.*turtlebot3_house"):
        open_source("sim:atlantis")


def test_carmen_odometry_choice(tmp_path):
    log = cut_carmen_log(_require(DATA / "aces.clf.bz2"), tmp_path / "aces_head.clf", 400)
    logged = read_carmen(log, odometry="as_logged").scan_odometry()
    auto = open_source(str(log))
    assert "odometry interpolated at" in auto.description
    assert not np.allclose(auto.scan_odometry, logged)
    kept = open_source(str(log), carmen_odometry="as_logged")
    np.testing.assert_array_equal(kept.scan_odometry, logged)
    assert "interpolated" not in kept.description
    with pytest.raises(InputError, match="CARMEN odometry must be"):
        open_source(str(log), carmen_odometry="nearest")


def test_mean_std_of_one_value_prints_no_nan():
    from fusion_slam.eval.statistics import ErrorStats

    assert mean_std(ErrorStats.from_values(np.array([0.5, 0.7]))) == "0.6000 ± 0.1414"
    # One value has no sample standard deviation: the mean alone, not "± nan".
    assert mean_std(ErrorStats.from_values(np.array([0.25]))) == "0.2500 (1 value)"
    assert mean_std(None) == "-"
