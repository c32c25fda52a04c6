"""Configs from Python: a preset name, a dict or a YAML/JSON file, resolved as glvl-localize
does."""

import numpy as np

import glvl
from conftest import FRAMES


def test_presets_are_listed_default_first():
    names = [name for name, _ in glvl.presets()]
    assert names[0] == glvl.default_preset() == "xfeat-lightglue"
    assert {"sift", "orb", "sift-exhaustive", "orb-exhaustive"} <= set(names)
    assert all(description for _, description in glvl.presets())
    assert glvl.preset("orb")["detector"]["name"] == "orb"


def test_resolve_config_merges_a_dict_over_its_preset():
    resolved = glvl.resolve_config({"preset": "orb", "detector": {"max_features": 1000}})
    assert resolved["preset"] == "orb"
    assert resolved["detector"] == {"name": "orb", "max_features": 1000, "fast_threshold": 10}
    assert glvl.resolve_config()["preset"] == "xfeat-lightglue"
    assert glvl.resolve_config(preset="orb") == glvl.resolve_config("orb")


def test_localizer_from_preset_dict_or_file_gives_the_same_config(geo_map, tmp_path):
    as_dict = glvl.Localizer(geo_map, {"preset": "orb", "detector": {"max_features": 1000}})
    config = as_dict.config
    assert config["preset"] == "orb" and config["detector"]["max_features"] == 1000
    assert config["localizer"]["top_k"] == 5  # every default filled in
    yaml_file = tmp_path / "run.yaml"
    yaml_file.write_text("preset: orb\ndetector: {max_features: 1000}\n")
    assert glvl.Localizer(geo_map, yaml_file).config == config  # a pathlib.Path
    assert glvl.Localizer(geo_map, str(yaml_file)).config == config  # a str ending in .yaml
    json_file = tmp_path / "run.json"
    json_file.write_text('{"detector": {"max_features": 1000}}')
    assert glvl.Localizer(geo_map, json_file, preset="orb").config == config
    assert glvl.Localizer(geo_map, "orb").config == glvl.Localizer(geo_map, preset="orb").config
    # The resolved config, saved and loaded again, builds the same localizer.
    saved = tmp_path / "config.yaml"
    saved.write_text(as_dict.config_yaml)
    assert glvl.load_config(saved) == config
    assert glvl.Localizer(geo_map, saved).config == config


def test_config_dicts_take_numpy_scalars_and_lists():
    text = glvl.config_to_yaml({"a": np.float32(0.5), "b": np.arange(3), "c": {"d": True}})
    assert glvl.load_config.__doc__  # documented
    assert "a: 0.5" in text and "d: true" in text
    assert glvl.config_to_yaml({"b": [0, 1, 2]}) == glvl.config_to_yaml({"b": np.arange(3)})


def test_index_is_saved_and_loaded(geo_map, tmp_path, camera):
    index = tmp_path / "brighton.index"
    built = glvl.Localizer(geo_map, "orb", index_path=index)
    assert not built.index_loaded and index.exists()
    loaded = glvl.Localizer(geo_map, "orb", index_path=index)
    assert loaded.index_loaded and len(loaded.patches) == len(built.patches)
    frame = FRAMES / "DJI_0031.JPG"
    a = built.localize_file(frame, camera=camera)
    b = loaded.localize_file(frame, camera=camera)
    assert (a.success, a.lat, a.lon, a.inliers) == (b.success, b.lat, b.lon, b.inliers)


def test_progress_is_reported_while_the_index_builds(geo_map):
    calls = []
    glvl.Localizer(geo_map, "orb", progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1][0] == calls[-1][1]
