"""Marker settings come from config/hand_grip_node.yaml only (issue 13): every field is a node
parameter, a missing or unknown key is a ValueError naming it, and each one shapes the markers."""
import dataclasses
import shutil

import pytest
import simcore
import yaml
from visualization_msgs.msg import Marker

from hand_grip_node.core.config import resolve_config_dir
from hand_grip_node.ros.markers import MARKER_PARAMETERS, MarkerSettings, grip_markers
from hand_grip_node.ros.node import CONFIG_FILE, PARAMETERS, PARAMS_KEY, load_defaults


def _markers_section():
    data = yaml.safe_load((resolve_config_dir() / CONFIG_FILE).read_text())
    return data[PARAMS_KEY]["ros__parameters"]["markers"]


def test_every_field_is_a_node_parameter_with_the_yaml_value():
    assert set(MARKER_PARAMETERS) <= set(PARAMETERS)
    settings = MarkerSettings.from_parameters(load_defaults().__getitem__)
    section = _markers_section()
    assert set(section) - {"enabled"} == {f.name for f in dataclasses.fields(MarkerSettings)}
    for field in dataclasses.fields(MarkerSettings):
        assert getattr(settings, field.name) == float(section[field.name]), field.name
    assert all(f.default is dataclasses.MISSING for f in dataclasses.fields(MarkerSettings))


def _config_copy(tmp_path, monkeypatch, edit):
    folder = tmp_path / "config"
    shutil.copytree(resolve_config_dir(), folder)
    path = folder / CONFIG_FILE
    data = yaml.safe_load(path.read_text())
    edit(data[PARAMS_KEY]["ros__parameters"]["markers"])
    path.write_text(yaml.safe_dump(data))
    monkeypatch.setenv("HAND_GRIP_CONFIG_DIR", str(folder))


def test_a_missing_marker_key_is_named(tmp_path, monkeypatch):
    _config_copy(tmp_path, monkeypatch, lambda m: m.pop("text_height"))
    with pytest.raises(ValueError, match=r"missing markers\.text_height"):
        load_defaults()


def test_an_unknown_marker_key_is_named(tmp_path, monkeypatch):
    _config_copy(tmp_path, monkeypatch, lambda m: m.update(text_hieght=0.02))
    with pytest.raises(ValueError, match=r"unknown markers\.text_hieght"):
        load_defaults()


def test_each_setting_shapes_its_markers(cfg, reference_evaluation):
    _, result = reference_evaluation
    values = {name: 0.001 * (i + 2) for i, name in enumerate(MARKER_PARAMETERS)}
    s = MarkerSettings.from_parameters(values.__getitem__)
    handle = cfg.handle_geometry("jug")
    array = grip_markers(result, simcore.hand_description(cfg), handle, 0, s)
    by_ns = {}
    for m in array.markers[1:]:
        by_ns.setdefault(m.ns, []).append(m)
    (wall,) = by_ns["wall"]
    assert (wall.scale.x, wall.scale.y, wall.scale.z) == (s.wall_size, s.wall_size, s.wall_thickness)
    assert wall.pose.position.z == pytest.approx(-0.5 * s.wall_thickness)
    (label,) = by_ns["label"]
    assert label.type == Marker.TEXT_VIEW_FACING and label.scale.z == s.text_height
    assert label.pose.position.y == pytest.approx(0.5 * handle["height"] + 2 * s.text_height)
    assert by_ns["fingertip_contacts"], "the reference grip has fingertip contacts"
    for m in by_ns["fingertip_contacts"]:
        assert m.scale.x == pytest.approx(s.contact_diameter * s.fingertip_contact_scale)
    for m in by_ns.get("contacts", []):
        assert m.scale.x == pytest.approx(s.contact_diameter)
    arrows = by_ns["contact_forces"]
    assert arrows
    for arrow in arrows:
        assert (arrow.scale.x, arrow.scale.y, arrow.scale.z) == pytest.approx(
            (s.arrow_shaft_diameter, s.arrow_head_diameter, s.arrow_head_length))
    forces = sorted(sum(v * v for v in c.force) ** 0.5 for c in result.contacts)
    lengths = sorted(((a.points[1].x - a.points[0].x) ** 2 + (a.points[1].y - a.points[0].y) ** 2
                      + (a.points[1].z - a.points[0].z) ** 2) ** 0.5 for a in arrows)
    assert lengths == pytest.approx([f * s.force_scale for f in forces if f > 0])
