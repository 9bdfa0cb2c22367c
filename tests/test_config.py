"""SlamConfig defaults and slam_gmapping parameter names."""

from __future__ import annotations

import pytest

from fusion_slam import SlamConfig
from fusion_slam.config import GMAPPING_NO_EQUIVALENT, GMAPPING_PARAMETERS

# slam_gmapping's parameter names, as listed on its ROS wiki page.
GMAPPING_NAMES = [
    "particles",
    "delta",
    "maxRange",
    "maxUrange",
    "sigma",
    "kernelSize",
    "lstep",
    "astep",
    "iterations",
    "lsigma",
    "ogain",
    "lskip",
    "minimumScore",
    "srr",
    "srt",
    "str",
    "stt",
    "linearUpdate",
    "angularUpdate",
    "temporalUpdate",
    "resampleThreshold",
    "llsamplerange",
    "llsamplestep",
    "lasamplerange",
    "lasamplestep",
    "occ_thresh",
]


def test_every_gmapping_name_is_mapped():
    assert sorted(GMAPPING_PARAMETERS) == sorted(GMAPPING_NAMES)


def test_from_gmapping_maps_values():
    c = SlamConfig.from_gmapping(
        {
            "particles": 50,
            "delta": 0.1,
            "maxUrange": 5.5,
            "sigma": 0.06,
            "kernelSize": 2,
            "srr": 0.2,
            "srt": 0.3,
            "str": 0.1,
            "stt": 0.4,
            "linearUpdate": 0.5,
            "angularUpdate": 0.25,
            "temporalUpdate": 3.0,
            "occ_thresh": 0.3,
            "lskip": 1,
            "llsamplerange": 0.02,
            "minimumScore": 50,
        }
    )
    assert c.method == "gmapping"
    assert (c.particles, c.resolution, c.max_usable_range, c.score_sigma) == (50, 0.1, 5.5, 0.06)
    assert c.kernel_size == 2 and c.beam_skip == 1 and c.min_score == 50
    # (s / 2)²: see SlamConfig.from_gmapping
    assert c.alpha3 == pytest.approx(0.01) and c.alpha4 == pytest.approx(0.0225)
    assert c.alpha2 == pytest.approx(0.0025) and c.alpha1 == pytest.approx(0.04)
    assert (c.linear_update, c.angular_update, c.temporal_update) == (0.5, 0.25, 3.0)
    assert c.occ_threshold == 0.3 and c.sample_range_xy == 0.02


def test_from_gmapping_defaults_equal_gmapping_defaults():
    # slam_gmapping's documented defaults give SlamConfig's own defaults...
    defaults = {
        "particles": 30,
        "delta": 0.05,
        "sigma": 0.05,
        "kernelSize": 1,
        "lstep": 0.05,
        "astep": 0.05,
        "iterations": 5,
        "lsigma": 0.075,
        "ogain": 3.0,
        "lskip": 0,
        "minimumScore": 0.0,
        "srr": 0.1,
        "srt": 0.2,
        "str": 0.1,
        "stt": 0.2,
        "linearUpdate": 1.0,
        "angularUpdate": 0.5,
        "temporalUpdate": -1.0,
        "resampleThreshold": 0.5,
        "llsamplerange": 0.01,
        "llsamplestep": 0.01,
        "lasamplerange": 0.005,
        "lasamplestep": 0.005,
        "occ_thresh": 0.25,
    }
    c = SlamConfig.from_gmapping(defaults, method="fusion")
    d = SlamConfig()
    for f in ("alpha1", "alpha2", "alpha3", "alpha4"):
        assert getattr(c, f) == pytest.approx(getattr(d, f))
    # ... except the update gate, which processes twice as many scans by default, and the
    # weight tempering, flatter by default.
    assert (c.linear_update, c.angular_update) == (1.0, 0.5)
    assert c.observation_gain == 3.0 and d.observation_gain == 1.5
    # The unmatched-beam penalty is GMapping's nullLikelihood (-0.5 / lsigma) in both.
    assert c.unmatched_distance**2 == pytest.approx(0.5, abs=1e-4)
    same_alphas = {f: getattr(d, f) for f in ("alpha1", "alpha2", "alpha3", "alpha4")}
    changed = c.replace(linear_update=0.5, angular_update=0.25, observation_gain=1.5)
    assert changed.replace(**same_alphas) == d


def test_from_gmapping_rejects_unknown_and_warns_on_ros_only():
    with pytest.raises(ValueError, match="unknown slam_gmapping parameter 'particle'"):
        SlamConfig.from_gmapping({"particle": 30})
    with pytest.raises(TypeError, match="delta"):
        SlamConfig.from_gmapping({"delta": "fine"})
    with pytest.raises(ValueError, match="particles"):
        SlamConfig.from_gmapping({"particles": 0})
    with pytest.raises(ValueError, match="srr is a standard deviation and must be >= 0"):
        SlamConfig.from_gmapping({"srr": -0.1})
    assert "xmin" in GMAPPING_NO_EQUIVALENT
    with pytest.warns(UserWarning, match="xmin"):
        c = SlamConfig.from_gmapping({"xmin": -100.0, "particles": 5})
    assert c.particles == 5


def test_from_dict_and_to_dict_round_trip():
    c = SlamConfig(method="rbpf", particles=7, fused_weight=False)
    assert SlamConfig.from_dict(c.to_dict()) == c
    with pytest.raises(ValueError, match="unknown SlamConfig"):
        SlamConfig.from_dict({"partcles": 3})


def test_fields_and_defaults_are_the_cores():
    # The core (src/config.rs, FIELDS) owns the fields, their defaults and bounds; the
    # dataclass repeats names and defaults only to type and document them.
    from dataclasses import fields

    from fusion_slam import _core

    assert [f.name for f in fields(SlamConfig)] == list(_core.CONFIG_DEFAULTS)
    defaults = SlamConfig().to_dict()
    assert defaults == _core.CONFIG_DEFAULTS
    for name, value in _core.CONFIG_DEFAULTS.items():
        assert type(defaults[name]) is type(value), name


def test_limits_come_from_the_field_table():
    from fusion_slam import _core

    assert _core.LIMITS["particles"] == 100_000 and _core.LIMITS["seed"] == 2**64 - 1
    assert _core.LIMITS["scan_latency"] == 60.0 and _core.LIMITS["beams"] == 2**20
    for name in set(_core.LIMITS) - {"beams", "map_cells", "laser_offset"}:
        with pytest.raises(ValueError, match=f"{name} must be <="):
            SlamConfig(**{name: type(_core.LIMITS[name])(_core.LIMITS[name] * 2)})


def test_the_typed_names_are_the_cores():
    from typing import get_args

    from fusion_slam.config import Method, ResamplerName

    for name, names in (("method", Method), ("resampler", ResamplerName)):
        for value in get_args(names):
            assert getattr(SlamConfig(**{name: value}), name) == value
        listed = ", ".join(repr(v) for v in get_args(names))
        with pytest.raises(ValueError, match=rf"{name} must be one of \({listed}\)"):
            SlamConfig(**{name: "other"})
