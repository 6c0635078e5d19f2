"""Protocol files: every shipped one loads; every rule broken gives a ProtocolError that names
the file, the key path, the value and what is accepted."""

from __future__ import annotations

import copy
import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pydantic
import pytest
import yaml

import interfaces
import workpieces
from analysis.posthoc import PADJUST_METHODS
from study import ProtocolError, load_protocol
from study.protocol import AnalysisPlan

ROOT = Path(__file__).resolve().parents[2]
PROTOCOLS = sorted((ROOT / "protocols").glob("*.yaml"))
CHAIR = ROOT / "protocols" / "chair_sanding.yaml"
TEST_OBJECT = ROOT / "protocols" / "test_object.yaml"


def _write(tmp_path: Path, data: dict[str, Any], name: str = "p.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _chair() -> dict[str, Any]:
    return yaml.safe_load(CHAIR.read_text(encoding="utf-8"))


def test_every_shipped_protocol_exists() -> None:
    assert {p.name for p in PROTOCOLS} >= {
        "box_sanding.yaml",
        "chair_sanding.yaml",
        "test_object.yaml",
    }


@pytest.mark.parametrize("path", PROTOCOLS, ids=lambda p: p.name)
def test_every_protocol_in_protocols_loads_with_a_consistent_task(path: Path) -> None:
    proto = load_protocol(path)
    assert proto.path == path
    assert proto.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    wp = workpieces.get(proto.workpiece)
    assert proto.target in wp.regions
    config = proto.task_config(seed=7)
    assert isinstance(config, interfaces.TaskConfig) and config.seed == 7
    for key, value in proto.task.items():
        assert getattr(config, key) == value
    if proto.kind == "study":
        assert len(proto.conditions) >= 2
        assert all(isinstance(c, interfaces.Condition) for c in proto.conditions)
        assert proto.questionnaires.after_each
        for h in proto.hypotheses:
            assert h.condition in proto.condition_names
    else:
        assert proto.contact_sets and not proto.conditions


def test_the_box_study_is_the_papers_first() -> None:
    proto = load_protocol(ROOT / "protocols" / "box_sanding.yaml")
    assert set(proto.condition_names) == {"R-H/D", "R-H/M", "R-X", "R-H", "H-H"}
    assert proto.questionnaires.after_each == ("understanding", "tlx", "quesi")
    assert [h.id for h in proto.hypotheses] == ["H1.1", "H1.2", "H2.1", "H2.2", "H3"]
    assert proto.sensor == "hmd"
    # tau between 2 and 2.5 times the HMD's depth noise
    sigma = workpieces.SENSORS["hmd"].noise_sigma_m
    assert 2 * sigma <= proto.task_config(0).tau <= 2.5 * sigma


def test_the_chair_study_is_the_papers_second() -> None:
    proto = load_protocol(CHAIR)
    assert proto.condition_names == ("R-X", "R-H", "H-H", "R-T", "T-T")
    assert "ueq" in proto.questionnaires.after_each
    assert {h.id for h in proto.hypotheses} >= {"H1", "H2", "H3", "H4"}
    assert proto.sensor == "rgbd" and proto.target == "seat_area"


def test_the_test_object_evaluation_has_several_sets_per_region() -> None:
    proto = load_protocol(TEST_OBJECT)
    assert proto.kind == "segmentation_evaluation"
    assert set(proto.contact_sets) == set(workpieces.get("test_object").regions)
    assert all(len(sets) >= 2 for sets in proto.contact_sets.values())
    assert not proto.questionnaires.after_each and not proto.hypotheses


def test_a_protocol_is_frozen() -> None:
    proto = load_protocol(CHAIR)
    with pytest.raises(pydantic.ValidationError):
        proto.title = "x"  # type: ignore[misc]
    with pytest.raises(pydantic.ValidationError):
        proto.counterbalancing.seed = 3  # type: ignore[misc]


def test_an_inline_condition_is_built_from_the_parts(tmp_path: Path) -> None:
    data = _chair()
    data["conditions"].append(
        {
            "name": "T-H",
            "input_device": "tablet",
            "feedback_display": "hmd",
            "feedback_timing": "discrete",
            "model_overlay": True,
        }
    )
    proto = load_protocol(_write(tmp_path, data))
    cond = proto.condition("T-H")
    assert cond == interfaces.Condition("T-H", "tablet", "hmd", "discrete", True, True)
    assert "T-H" not in interfaces.CONDITIONS  # loading registers nothing


def test_defaults_fill_what_a_protocol_leaves_out(tmp_path: Path) -> None:
    data = {"title": "t", "workpiece": "chair", "conditions": ["R-X", "T-T"]}
    proto = load_protocol(_write(tmp_path, data))
    assert proto.target == workpieces.get("chair").default_target
    assert proto.steps == ("intro", "contacts", "edit", "plan_validate", "deploy")
    assert proto.counterbalancing.design == "williams" and proto.participants == 20
    assert (proto.analysis.alpha, proto.analysis.hf_threshold, proto.analysis.padjust) == (
        0.05,
        0.75,
        "bonf",
    )
    assert proto.task_config(0) == interfaces.TaskConfig(seed=0)


def test_the_padjust_choices_are_those_analysis_accepts() -> None:
    choices = AnalysisPlan.model_fields["padjust"].annotation.__args__  # type: ignore[union-attr]
    assert set(choices) <= set(PADJUST_METHODS)


def _cond(d: dict[str, Any], **parts: Any) -> None:
    d["conditions"].append({"name": "X1", **parts})


_OK_PARTS = {
    "input_device": "robot",
    "feedback_display": "hmd",
    "feedback_timing": "continuous",
    "model_overlay": False,
}

#: (label, change to the chair protocol, key path, fragments the message must hold)
BAD: list[tuple[str, Callable[[dict[str, Any]], Any], str, tuple[str, ...]]] = [
    (
        "bad timing",
        lambda d: _cond(d, **{**_OK_PARTS, "feedback_timing": "sometimes"}),
        "conditions[5].feedback_timing",
        ("'sometimes'", "'none', 'discrete' or 'continuous'"),
    ),
    (
        "unknown condition",
        lambda d: d["conditions"].__setitem__(3, "T-X"),
        "conditions[3]",
        ("'T-X'", "known: R-X, R-H/D"),
    ),
    (
        "inconsistent inline",
        lambda d: _cond(
            d,
            **{
                **_OK_PARTS,
                "feedback_display": "none",
                "feedback_timing": "none",
                "input_device": "tablet",
            },
        ),
        "conditions[5]",
        ("tablet", "feedback_display cannot be 'none'"),
    ),
    (
        "inline lacks parts",
        lambda d: _cond(d, input_device="tablet"),
        "conditions[5]",
        ("lacks feedback_display, feedback_timing, model_overlay",),
    ),
    (
        "inline redefines a registered name",
        lambda d: d["conditions"].append({"name": "R-X", **_OK_PARTS}),
        "conditions[5]",
        ("'R-X' is a registered condition",),
    ),
    (
        "overlay not a bool",
        lambda d: _cond(d, **{**_OK_PARTS, "model_overlay": "yes"}),
        "conditions[5].model_overlay",
        ("valid boolean", "'yes'"),
    ),
    ("duplicate condition", lambda d: d["conditions"].append("R-X"), "conditions[5]", ("twice",)),
    (
        "one condition",
        lambda d: d.__setitem__("conditions", ["R-X"]),
        "conditions",
        ("at least 2",),
    ),
    (
        "unknown top key",
        lambda d: d.__setitem__("colour", "red"),
        "colour",
        ("unknown key", "accepted: kind, title"),
    ),
    (
        "unknown nested key",
        lambda d: d["counterbalancing"].__setitem__("sed", 1),
        "counterbalancing.sed",
        ("unknown key", "accepted: design, seed"),
    ),
    (
        "unknown design",
        lambda d: d["counterbalancing"].__setitem__("design", "greco"),
        "counterbalancing.design",
        ("'greco'", "'williams', 'latin' or 'random'"),
    ),
    ("missing title", lambda d: d.pop("title"), "title", ("required key missing",)),
    ("missing workpiece", lambda d: d.pop("workpiece"), "workpiece", ("required key missing",)),
    ("negative tau", lambda d: d["task"].__setitem__("tau", -1), "task.tau", ("> 0", "-1")),
    (
        "text tau",
        lambda d: d["task"].__setitem__("tau", "abc"),
        "task.tau",
        ("expected float", "'abc'"),
    ),
    (
        "bool tau",
        lambda d: d["task"].__setitem__("tau", True),
        "task.tau",
        ("expected float", "True"),
    ),
    (
        "fractional iterations",
        lambda d: d["task"].__setitem__("iterations_per_update", 2.5),
        "task.iterations_per_update",
        ("expected int", "2.5"),
    ),
    (
        "text obstacle height",
        lambda d: d["task"].__setitem__("obstacle_height_m", "high"),
        "task.obstacle_height_m",
        ("expected float | None", "'high'"),
    ),
    (
        "unknown task key",
        lambda d: d["task"].__setitem__("taus", 1),
        "task.taus",
        ("unknown task parameter", "accepted: tau, primitives"),
    ),
    (
        "unknown tool",
        lambda d: d["task"].__setitem__("tool", "hammer"),
        "task.tool",
        ("'hammer'", "orbital125"),
    ),
    ("task seed", lambda d: d["task"].__setitem__("seed", 1), "task.seed", ("per session",)),
    (
        "primitives not names",
        lambda d: d["task"].__setitem__("primitives", "plane"),
        "task.primitives",
        ("expected tuple[str, ...]", "'plane'"),
    ),
    (
        "unknown primitive",
        lambda d: d["task"].__setitem__("primitives", ["plane", "cone"]),
        "task.primitives",
        ("unknown primitives ['cone']", "accepted: line, plane"),
    ),
    (
        "no primitive",
        lambda d: d["task"].__setitem__("primitives", []),
        "task.primitives",
        ("at least one primitive",),
    ),
    (
        "unknown workpiece",
        lambda d: d.__setitem__("workpiece", "table"),
        "workpiece",
        ("'table'", "known: box, chair, test_object"),
    ),
    (
        "unknown target",
        lambda d: d.__setitem__("target", "legs"),
        "target",
        ("'legs'", "accepted: seat, seat_area"),
    ),
    (
        "unknown sensor",
        lambda d: d.__setitem__("sensor", "lidar"),
        "sensor",
        ("'lidar'", "accepted: rgbd, hmd"),
    ),
    (
        "steps out of order",
        lambda d: d.__setitem__("steps", ["contacts", "intro"]),
        "steps",
        ("in the order intro, contacts",),
    ),
    (
        "steps without contacts",
        lambda d: d.__setitem__("steps", ["intro", "deploy"]),
        "steps",
        ("must include 'contacts'",),
    ),
    (
        "unknown step",
        lambda d: d.__setitem__("steps", ["contacts", "sanding"]),
        "steps[1]",
        ("'sanding'", "'plan_validate'"),
    ),
    (
        "unknown questionnaire",
        lambda d: d["questionnaires"]["after_each"].append("sus"),
        "questionnaires.after_each[4]",
        ("'sus'", "accepted: tlx"),
    ),
    (
        "questionnaire twice",
        lambda d: d["questionnaires"]["after_each"].append("tlx"),
        "questionnaires.after_each[4]",
        ("twice",),
    ),
    (
        "hypothesis about an absent condition",
        lambda d: d["hypotheses"][0].__setitem__("condition", "R-H/D"),
        "hypotheses[0].condition",
        ("'R-H/D'", "R-X, R-H, H-H, R-T, T-T"),
    ),
    (
        "hypothesis vs an absent condition",
        lambda d: d["hypotheses"][1].__setitem__("vs", ["H-T"]),
        "hypotheses[1].vs",
        ("'H-T'",),
    ),
    (
        "hypothesis on an unmeasured measure",
        lambda d: d["hypotheses"][0].__setitem__("measure", "sus_overall"),
        "hypotheses[0].measure",
        ("'sus_overall'", "tlx_overall", "time_on_task_s"),
    ),
    (
        "hypothesis with an unknown claim",
        lambda d: d["hypotheses"][0].__setitem__("claim", "best"),
        "hypotheses[0]",
        ("'best'", "lowest, highest"),
    ),
    (
        "alpha above 1",
        lambda d: d["analysis"].__setitem__("alpha", 1.5),
        "analysis.alpha",
        ("less than 1", "1.5"),
    ),
    (
        "unknown padjust",
        lambda d: d["analysis"].__setitem__("padjust", "fdr"),
        "analysis.padjust",
        ("'fdr'", "'bonf', 'holm' or 'none'"),
    ),
    (
        "no participants",
        lambda d: d.__setitem__("participants", 0),
        "participants",
        ("greater than or equal to 1",),
    ),
    (
        "unknown kind",
        lambda d: d.__setitem__("kind", "survey"),
        "kind",
        ("'survey'", "'study' or 'segmentation_evaluation'"),
    ),
    (
        "contact sets in a study",
        lambda d: d.__setitem__("contact_sets", {"seat": [{"k": 3, "seed": 0}]}),
        "contact_sets",
        ("only a segmentation_evaluation",),
    ),
]


@pytest.mark.parametrize(
    ("change", "key", "fragments"), [b[1:] for b in BAD], ids=[b[0] for b in BAD]
)
def test_a_broken_rule_names_file_key_value_and_what_is_accepted(
    tmp_path: Path, change: Callable[[dict[str, Any]], Any], key: str, fragments: tuple[str, ...]
) -> None:
    data = copy.deepcopy(_chair())
    change(data)
    path = _write(tmp_path, data, "broken.yaml")
    with pytest.raises(ProtocolError) as info:
        load_protocol(path)
    err = info.value
    assert err.key == key
    assert str(err).startswith(f"{path}: {key}: ")
    for fragment in fragments:
        assert fragment in str(err)


def _test_object() -> dict[str, Any]:
    return yaml.safe_load(TEST_OBJECT.read_text(encoding="utf-8"))


BAD_EVALUATION: list[tuple[str, Callable[[dict[str, Any]], Any], str, str]] = [
    ("no contact sets", lambda d: d.pop("contact_sets"), "contact_sets", "needs contact sets"),
    (
        "unknown region",
        lambda d: d["contact_sets"].__setitem__("lid", [{"k": 3, "seed": 0}]),
        "contact_sets.lid",
        "accepted: flat_top",
    ),
    (
        "k and points",
        lambda d: d["contact_sets"]["slope"].append({"k": 3, "seed": 0, "points": [[0, 0, 0]]}),
        "contact_sets.slope[3]",
        "either k (with seed) or points",
    ),
    (
        "k without seed",
        lambda d: d["contact_sets"]["slope"].append({"k": 3}),
        "contact_sets.slope[3]",
        "needs a seed",
    ),
    (
        "point of two coordinates",
        lambda d: d["contact_sets"]["slope"].append({"points": [[0, 0]]}),
        "contact_sets.slope[3].points[0]",
        "[0, 0]",
    ),
    (
        "questionnaires in an evaluation",
        lambda d: d.__setitem__("questionnaires", {"after_each": ["tlx"]}),
        "questionnaires",
        "has none",
    ),
    (
        "conditions in an evaluation",
        lambda d: d.__setitem__("conditions", ["R-X", "T-T"]),
        "conditions",
        "has none",
    ),
]


@pytest.mark.parametrize(
    ("change", "key", "fragment"),
    [b[1:] for b in BAD_EVALUATION],
    ids=[b[0] for b in BAD_EVALUATION],
)
def test_a_broken_segmentation_evaluation_names_the_key(
    tmp_path: Path, change: Callable[[dict[str, Any]], Any], key: str, fragment: str
) -> None:
    data = _test_object()
    change(data)
    with pytest.raises(ProtocolError) as info:
        load_protocol(_write(tmp_path, data))
    assert info.value.key.startswith(key)
    assert fragment in str(info.value)


def test_explicit_contact_points_are_accepted(tmp_path: Path) -> None:
    data = _test_object()
    data["contact_sets"]["slope"].append({"name": "mine", "points": [[0.0, 0.1, 0.2]]})
    sets = load_protocol(_write(tmp_path, data)).contact_sets["slope"]
    assert sets[-1].points == ((0.0, 0.1, 0.2),) and sets[-1].k is None


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("title: [unclosed", "cannot read the protocol as YAML"),
        ("- a\n- b\n", "expected a mapping"),
    ],
)
def test_a_file_that_is_no_protocol_is_refused(tmp_path: Path, text: str, fragment: str) -> None:
    path = tmp_path / "x.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ProtocolError, match=fragment) as info:
        load_protocol(path)
    assert str(info.value).startswith(str(path))


def test_a_missing_file_is_refused_by_name(tmp_path: Path) -> None:
    with pytest.raises(ProtocolError, match="protocol file not found"):
        load_protocol(tmp_path / "none.yaml")


def test_a_protocol_error_is_a_value_error() -> None:
    assert issubclass(ProtocolError, ValueError)


def test_simulation_parameters_are_checked_by_the_simulated_participants(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`simulation:` is validated by study.simulated.SimulationParams.from_mapping; its error
    (naming simulation.<key>) comes back as a ProtocolError with the file."""
    import sys
    import types

    class Params:
        @classmethod
        def from_mapping(cls, data: dict[str, Any]) -> Params:
            if data.get("patience_s", 1) <= 0:
                raise ValueError(
                    f"simulation.patience_s: must be > 0 s; got {data['patience_s']!r}"
                )
            return cls()

    fake = types.ModuleType("study.simulated")
    fake.SimulationParams = Params  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "study.simulated", fake)
    data = _chair()
    data["simulation"] = {"patience_s": 30}
    load_protocol(_write(tmp_path, data))
    data["simulation"] = {"patience_s": -1}
    path = _write(tmp_path, data)
    with pytest.raises(ProtocolError) as info:
        load_protocol(path)
    assert info.value.key == "simulation.patience_s"
    assert str(info.value) == f"{path}: simulation.patience_s: must be > 0 s; got -1"


def test_every_contact_set_of_the_evaluation_can_be_sampled_on_its_region() -> None:
    proto = load_protocol(TEST_OBJECT)
    wp = workpieces.get(proto.workpiece)
    for region, sets in proto.contact_sets.items():
        for cs in sets:
            assert cs.k is not None and cs.seed is not None
            pts = wp.sample_contacts(
                region, cs.k, seed=cs.seed, outside_fraction=cs.outside_fraction, noise_m=cs.noise_m
            )
            assert pts.shape == (cs.k, 3)
            # most of them on the region (sample_contacts puts 10 % just outside it; on the
            # slope and the sphere cap one or two more fall outside region_mask)
            inside = wp.region_mask(pts, region, tol_m=0.005)
            assert inside.sum() >= 0.75 * cs.k


# --------------------------------------------------------------------------- projector block
PROJECTOR = {
    "K": [[500.0, 0.0, 320.0], [0.0, 500.0, 200.0], [0.0, 0.0, 1.0]],
    "T_world_projector": [[1, 0, 0, 0.02], [0, -1, 0, 0.01], [0, 0, -1, 0.9], [0, 0, 0, 1]],
    "width": 640,
    "height": 400,
}


def test_the_projector_block_is_optional_and_read_as_the_projector_view_takes_it(
    tmp_path: Path,
) -> None:
    assert load_protocol(CHAIR).projector is None
    proto = load_protocol(_write(tmp_path, {**_chair(), "projector": PROJECTOR}))
    assert proto.projector is not None
    from interfaces.web import ProjectorConfig

    cfg = ProjectorConfig.from_mapping(proto.projector.mapping())
    np.testing.assert_array_equal(cfg.K, PROJECTOR["K"])
    np.testing.assert_array_equal(cfg.T_world_projector, PROJECTOR["T_world_projector"])
    assert (cfg.width, cfg.height) == (640, 400)
    # a world point straight below the projector lands on the principal point
    np.testing.assert_allclose(cfg.pixels([[0.02, 0.01, 0.0]]), [[320.0, 200.0]])


def _with(**changes: Any) -> dict[str, Any]:
    block = copy.deepcopy(PROJECTOR)
    for key, value in changes.items():
        if value is None:
            del block[key]
        else:
            block[key] = value
    return block


@pytest.mark.parametrize(
    ("block", "key", "fragment"),
    [
        (_with(K=[[500.0, 0.0, 320.0], [0.0, 500.0, 200.0]]), "projector.K[2]", "too short"),
        (_with(K=[[500, 0, 320], [0, 500, 200], [0, 0, "x"]]), "projector.K[2][2]", "'x'"),
        (_with(width=0), "projector.width", "greater than or equal to 1"),
        (_with(height=None), "projector.height", "required key missing"),
        ({**PROJECTOR, "fov": 40}, "projector.fov", "accepted: K, T_world_projector"),
        (
            _with(K=[[500.0, 0.0, 320.0], [0.0, 450.0, 200.0], [0.0, 0.0, 1.0]]),
            "projector.K",
            "fx == fy",
        ),
        (
            _with(K=[[500.0, 0.0, 300.0], [0.0, 500.0, 200.0], [0.0, 0.0, 1.0]]),
            "projector.K",
            "principal point",
        ),
        (
            _with(T_world_projector=[[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.9], [0, 0, 0, 1]]),
            "projector.T_world_projector",
            "rotation",
        ),
        ("a string", "projector", "valid dictionary"),
    ],
)
def test_a_broken_projector_block_names_its_key(
    tmp_path: Path, block: Any, key: str, fragment: str
) -> None:
    path = _write(tmp_path, {**_chair(), "projector": block})
    with pytest.raises(ProtocolError) as err:
        load_protocol(path)
    assert err.value.key == key, str(err.value)
    assert fragment in str(err.value)
    assert str(path) in str(err.value)
