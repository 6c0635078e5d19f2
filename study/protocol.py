"""A study protocol: one YAML file parsed once into frozen, validated objects.

Top-level keys (docs/STUDY.md has the reference): ``kind``, ``title``, ``description``,
``workpiece``, ``target``, ``sensor``, ``task`` (any `interfaces.TaskConfig` field but ``seed``),
``conditions`` (registered names or inline definitions), ``counterbalancing``, ``steps``,
``questionnaires``, ``hypotheses`` (the grammar of `analysis.hypotheses`), ``analysis``,
``participants``, ``simulation``, an optional ``projector`` (the projector's calibration: ``K``
3x3, ``T_world_projector`` 4x4, ``width``, ``height``; `surfstudy session` uses it when no
``--projector`` file is given) and, for ``kind: segmentation_evaluation``, ``contact_sets``.
Every error is a `ProtocolError` naming the file, the key path (``conditions[2].feedback_timing``),
the value and what is accepted.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import re
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, get_args

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    StrictBool,
    TypeAdapter,
    ValidationError,
    model_validator,
)

import segmentation
import workpieces
from analysis import BUILTIN_NAMES, Hypothesis, HypothesisError, builtin_registry, parse_hypotheses
from interfaces import CONDITIONS, Condition, ConditionError, TaskConfig, TaskError
from interfaces.conditions import FeedbackDisplay, FeedbackTiming, InputDevice

__all__ = [
    "OUTCOME_MEASURES",
    "STEPS",
    "AnalysisPlan",
    "ConditionSpec",
    "ContactSet",
    "Counterbalancing",
    "ProjectorBlock",
    "Protocol",
    "ProtocolError",
    "Questionnaires",
    "load_protocol",
]

Step = Literal["intro", "contacts", "edit", "plan_validate", "deploy"]
#: the steps of one condition in the order they run (S1 = contacts, S2 = edit, S3 = plan_validate)
STEPS: tuple[str, ...] = get_args(Step)

#: the objective outcome measures a session stores (hypotheses may name them next to the
#: questionnaire measures)
OUTCOME_MEASURES: tuple[str, ...] = (
    "time_on_task_s",
    "contact_points",
    "iou",
    "coverage",
    "off_target_area_m2",
    "validation_ok",
)

_CONDITION_PARTS = ("input_device", "feedback_display", "feedback_timing", "model_overlay")
_TASK_FIELDS = tuple(f.name for f in dataclasses.fields(TaskConfig) if f.name != "seed")


class ProtocolError(ValueError):
    """A protocol file is unreadable or breaks a rule; the message names file, key path,
    value and what is accepted."""

    def __init__(self, file: str | Path, key: str, problem: str) -> None:
        self.file = str(file)
        self.key = key
        self.problem = problem
        super().__init__(f"{file}: {key}: {problem}" if key else f"{file}: {problem}")


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class ConditionSpec(_Frozen):
    """One entry of ``conditions``: a registered name, or an inline definition from the parts
    of `interfaces.Condition` (all of them, under a name not yet registered)."""

    name: str = Field(min_length=1)
    input_device: InputDevice | None = None
    feedback_display: FeedbackDisplay | None = None
    feedback_timing: FeedbackTiming | None = None
    model_overlay: StrictBool | None = None
    edit_and_validate: StrictBool | None = None
    description: str = ""

    @model_validator(mode="before")
    @classmethod
    def _name_only(cls, data: Any) -> Any:
        return {"name": data} if isinstance(data, str) else data

    @model_validator(mode="after")
    def _resolvable(self) -> ConditionSpec:
        self.condition()
        return self

    @property
    def inline(self) -> bool:
        return any(getattr(self, p) is not None for p in (*_CONDITION_PARTS, "edit_and_validate"))

    def condition(self) -> Condition:
        """The `interfaces.Condition` this entry names or defines."""
        if not self.inline:
            if self.name not in CONDITIONS:
                raise ValueError(
                    f"unknown condition {self.name!r}; known: {', '.join(CONDITIONS)}; or define "
                    f"it inline with {', '.join(_CONDITION_PARTS)} (and edit_and_validate)"
                )
            return CONDITIONS[self.name]
        if self.name in CONDITIONS:
            raise ValueError(
                f"{self.name!r} is a registered condition; give it by name alone, or give the "
                "inline definition a new name"
            )
        missing = [p for p in _CONDITION_PARTS if getattr(self, p) is None]
        if missing:
            raise ValueError(
                f"inline condition {self.name!r} lacks {', '.join(missing)}; an inline "
                f"definition needs {', '.join(_CONDITION_PARTS)} (edit_and_validate defaults "
                "to true)"
            )
        try:
            return Condition(
                name=self.name,
                input_device=self.input_device,  # type: ignore[arg-type]
                feedback_display=self.feedback_display,  # type: ignore[arg-type]
                feedback_timing=self.feedback_timing,  # type: ignore[arg-type]
                model_overlay=bool(self.model_overlay),
                edit_and_validate=True
                if self.edit_and_validate is None
                else self.edit_and_validate,
                description=self.description,
            )
        except ConditionError as exc:
            raise ValueError(str(exc)) from None


class Counterbalancing(_Frozen):
    """How condition orders are assigned (`study.assign_orders`)."""

    design: Literal["williams", "latin", "random"] = "williams"
    seed: int = 0


class Questionnaires(_Frozen):
    """`analysis` questionnaire names answered after each condition and once at the end."""

    after_each: tuple[str, ...] = ()
    final: tuple[str, ...] = ()


class AnalysisPlan(_Frozen):
    """The statistics plan: significance level, the Huynh-Feldt/Greenhouse-Geisser switch on
    epsilon, the post-hoc p adjustment."""

    alpha: float = Field(default=0.05, gt=0, lt=1)
    hf_threshold: float = Field(default=0.75, gt=0, le=1)
    padjust: Literal["bonf", "holm", "none"] = "bonf"
    """As `analysis.posthoc`: Bonferroni, Holm or none."""


class ContactSet(_Frozen):
    """One set of contact points of a segmentation evaluation: sampled as a person would
    (`Workpiece.sample_contacts` with ``k`` and ``seed``) or given as ``points`` (metres,
    world frame)."""

    name: str = ""
    k: int | None = Field(default=None, ge=1)
    seed: int | None = None
    outside_fraction: float = Field(default=0.1, ge=0, lt=1)
    noise_m: float = Field(default=0.002, ge=0)
    points: tuple[tuple[float, float, float], ...] | None = None

    @model_validator(mode="after")
    def _one_source(self) -> ContactSet:
        if (self.k is None) == (self.points is None):
            raise ValueError("give either k (with seed) or points, not both and not neither")
        if self.k is not None and self.seed is None:
            raise ValueError("a sampled contact set (k) needs a seed")
        if self.points is not None and len(self.points) < 1:
            raise ValueError("points must hold at least one [x, y, z] point")
        return self


_Row3 = tuple[float, float, float]
_Row4 = tuple[float, float, float, float]


class ProjectorBlock(_Frozen):
    """The optional ``projector:`` block: the projector's calibration as
    `interfaces.web.ProjectorConfig` takes it (intrinsics in pixels, pose in the world frame
    in metres, resolution); checked by the same rules when the protocol is loaded."""

    K: tuple[_Row3, _Row3, _Row3]
    T_world_projector: tuple[_Row4, _Row4, _Row4, _Row4]
    width: int = Field(ge=1)
    height: int = Field(ge=1)

    def mapping(self) -> dict[str, Any]:
        """The block as `interfaces.web.ProjectorConfig.from_mapping` reads it."""
        return {
            "K": [list(r) for r in self.K],
            "T_world_projector": [list(r) for r in self.T_world_projector],
            "width": self.width,
            "height": self.height,
        }


class Protocol(_Frozen):
    """A validated study protocol (see the module docstring); build with `load_protocol`."""

    kind: Literal["study", "segmentation_evaluation"] = "study"
    title: str = Field(min_length=1)
    description: str = ""
    workpiece: str
    target: str = ""
    """The intended region; empty = the workpiece's default target."""
    sensor: str = "rgbd"
    task: dict[str, Any] = Field(default_factory=dict)
    """`TaskConfig` fields (not ``seed``: the runner sets it per session), type-checked
    (lists become tuples)."""
    condition_specs: tuple[ConditionSpec, ...] = Field((), alias="conditions")
    counterbalancing: Counterbalancing = Counterbalancing()
    steps: tuple[Step, ...] = STEPS  # type: ignore[assignment]
    questionnaires: Questionnaires = Questionnaires()
    hypotheses_raw: tuple[dict[str, Any], ...] = Field((), alias="hypotheses")
    analysis: AnalysisPlan = AnalysisPlan()
    participants: int = Field(default=20, ge=1)
    """Planned number of participants."""
    simulation: dict[str, Any] = Field(default_factory=dict)
    """Parameters of the simulated participants (`study.simulated.SimulationParams`)."""
    contact_sets: dict[str, tuple[ContactSet, ...]] = Field(default_factory=dict)
    """segmentation_evaluation only: region -> contact-point sets."""
    projector: ProjectorBlock | None = None
    """The projector's calibration (optional; see `ProjectorBlock`)."""

    _path: Path = PrivateAttr(default=Path())
    _text: str = PrivateAttr(default="")
    _hypotheses: tuple[Hypothesis, ...] = PrivateAttr(default=())

    @property
    def path(self) -> Path:
        return self._path

    @property
    def text(self) -> str:
        """The file's text as read (the snapshot a study directory keeps)."""
        return self._text

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self._text.encode("utf-8")).hexdigest()

    @property
    def conditions(self) -> tuple[Condition, ...]:
        return tuple(spec.condition() for spec in self.condition_specs)

    @property
    def condition_names(self) -> tuple[str, ...]:
        return tuple(spec.name for spec in self.condition_specs)

    def condition(self, name: str) -> Condition:
        """The protocol's condition called `name`."""
        for c in self.conditions:
            if c.name == name:
                return c
        raise ProtocolError(
            self._path,
            "conditions",
            f"no condition {name!r}; known: {', '.join(self.condition_names)}",
        )

    @property
    def hypotheses(self) -> tuple[Hypothesis, ...]:
        """The hypotheses as `analysis` reads them."""
        return self._hypotheses

    def task_config(self, seed: int) -> TaskConfig:
        """The task parameters of one session."""
        values: dict[str, Any] = {
            k: tuple(v) if isinstance(v, list) else v for k, v in self.task.items()
        }
        return TaskConfig(**values, seed=int(seed))


def load_protocol(path: str | Path) -> Protocol:
    """Read and validate a protocol file; raises `ProtocolError`."""
    p = Path(path)
    if not p.is_file():
        raise ProtocolError(p, "", "protocol file not found")
    try:
        text = p.read_text(encoding="utf-8")
        data = yaml.safe_load(text)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ProtocolError(p, "", f"cannot read the protocol as YAML: {exc}") from None
    if not isinstance(data, Mapping):
        raise ProtocolError(
            p, "", f"expected a mapping of keys at the top; got {type(data).__name__}"
        )
    try:
        proto = Protocol.model_validate(data)
    except ValidationError as exc:
        raise _from_validation(p, exc) from None
    _check_workpiece(p, proto)
    target = proto.target or workpieces.get(proto.workpiece).default_target
    proto = proto.model_copy(update={"target": target, "task": _check_task(p, proto.task)})
    proto._path = p
    proto._text = text
    _check_kind(p, proto)
    proto._hypotheses = _check_hypotheses(p, proto)
    _check_simulation(p, proto.simulation)
    _check_projector(p, proto.projector)
    return proto


# --- error messages ------------------------------------------------------------------------


def _loc(parts: Sequence[int | str]) -> str:
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _accepted_keys(loc: Sequence[int | str]) -> list[str]:
    """The keys accepted at the mapping that holds ``loc[-1]`` (for 'unknown key' errors)."""
    model: Any = Protocol
    for part in loc[:-1]:
        if isinstance(part, int) or model is None:
            continue
        fields = {(f.alias or n): f for n, f in model.model_fields.items()}
        field = fields.get(part)
        model = None
        if field is not None:
            for cand in (field.annotation, *getattr(field.annotation, "__args__", ())):
                for inner in (cand, *getattr(cand, "__args__", ())):
                    if isinstance(inner, type) and issubclass(inner, BaseModel):
                        model = inner
    if model is None:
        return []
    return [f.alias or n for n, f in model.model_fields.items()]


def _from_validation(path: Path, exc: ValidationError) -> ProtocolError:
    lines = []
    first_loc = ""
    for err in exc.errors():
        loc = tuple(err["loc"])
        key = _loc(loc)
        first_loc = first_loc or key
        if err["type"] == "extra_forbidden":
            accepted = _accepted_keys(loc)
            lines.append(f"{key}: unknown key; accepted: {', '.join(accepted)}")
        elif err["type"] == "missing" and loc and isinstance(loc[-1], int):
            lines.append(f"{key}: value missing (list too short); got {err.get('input')!r}")
        elif err["type"] == "missing":
            lines.append(f"{key}: required key missing")
        else:
            msg = str(err["msg"]).removeprefix("Value error, ")
            lines.append(f"{key}: {msg}; got {err.get('input')!r}")
    problem = "\n  ".join(lines)
    head, _, rest = problem.partition(": ")
    return ProtocolError(path, head, rest)


# --- cross-field checks --------------------------------------------------------------------


def _check_workpiece(path: Path, proto: Protocol) -> None:
    names = workpieces.names()
    if proto.workpiece not in names:
        raise ProtocolError(
            path, "workpiece", f"unknown workpiece {proto.workpiece!r}; known: {', '.join(names)}"
        )
    wp = workpieces.get(proto.workpiece)
    regions = tuple(wp.targets if proto.kind == "study" else wp.regions)
    if proto.target and proto.target not in regions:
        raise ProtocolError(
            path,
            "target",
            f"{proto.target!r} is not a target region of {proto.workpiece}; accepted: "
            f"{', '.join(regions)}",
        )
    if proto.sensor not in workpieces.SENSORS:
        raise ProtocolError(
            path,
            "sensor",
            f"unknown sensor {proto.sensor!r}; accepted: {', '.join(workpieces.SENSORS)}",
        )


def _check_task(path: Path, task: Mapping[str, Any]) -> dict[str, Any]:
    """The task parameters type-checked against `TaskConfig`'s fields and its own checks,
    one key at a time (the others at their defaults) so the error names its key."""
    hints = typing.get_type_hints(TaskConfig)
    out: dict[str, Any] = {}
    for key, value in task.items():
        if key == "seed":
            raise ProtocolError(
                path, "task.seed", "the seed is set per session by the runner, not in the protocol"
            )
        if key not in _TASK_FIELDS:
            raise ProtocolError(
                path, f"task.{key}", f"unknown task parameter; accepted: {', '.join(_TASK_FIELDS)}"
            )
        raw = tuple(value) if isinstance(value, list) else value
        try:
            out[key] = TypeAdapter(hints[key]).validate_python(raw, strict=True)
        except ValidationError as exc:
            wanted = str(hints[key]).replace("<class '", "").replace("'>", "")
            raise ProtocolError(
                path, f"task.{key}", f"expected {wanted}; got {value!r} ({exc.errors()[0]['msg']})"
            ) from None
        if key == "primitives":
            unknown = [n for n in out[key] if n not in segmentation.PRIMITIVES]
            if unknown or not out[key]:
                raise ProtocolError(
                    path,
                    "task.primitives",
                    f"unknown primitives {unknown}; accepted: {', '.join(segmentation.PRIMITIVES)}"
                    if unknown
                    else "needs at least one primitive",
                )
        try:
            TaskConfig(**{key: out[key]})
        except TaskError as exc:
            raise ProtocolError(path, f"task.{key}", str(exc)) from None
    try:
        TaskConfig(**out)
    except TaskError as exc:
        raise ProtocolError(path, "task", str(exc)) from None
    return out


def _check_kind(path: Path, proto: Protocol) -> None:
    if proto.kind == "segmentation_evaluation":
        for key, present in (
            ("conditions", proto.condition_specs),
            ("questionnaires", proto.questionnaires.after_each + proto.questionnaires.final),
            ("hypotheses", proto.hypotheses_raw),
        ):
            if present:
                raise ProtocolError(path, key, "a segmentation_evaluation protocol has none")
        if not proto.contact_sets:
            raise ProtocolError(
                path, "contact_sets", "a segmentation_evaluation needs contact sets per region"
            )
        regions = tuple(workpieces.get(proto.workpiece).regions)
        for region, sets in proto.contact_sets.items():
            if region not in regions:
                raise ProtocolError(
                    path,
                    f"contact_sets.{region}",
                    f"unknown region of {proto.workpiece}; accepted: {', '.join(regions)}",
                )
            if not sets:
                raise ProtocolError(path, f"contact_sets.{region}", "needs at least one set")
        return
    if proto.contact_sets:
        raise ProtocolError(path, "contact_sets", "only a segmentation_evaluation has contact sets")
    names = proto.condition_names
    if len(names) < 2:
        raise ProtocolError(
            path, "conditions", f"a study compares at least 2 conditions; got {list(names)}"
        )
    seen: set[str] = set()
    for i, name in enumerate(names):
        if name in seen:
            raise ProtocolError(path, f"conditions[{i}]", f"condition {name!r} is listed twice")
        seen.add(name)
    steps = proto.steps
    if "contacts" not in steps:
        raise ProtocolError(path, "steps", f"the steps must include 'contacts'; got {list(steps)}")
    if list(steps) != [s for s in STEPS if s in steps]:
        raise ProtocolError(
            path,
            "steps",
            f"steps run in the order {', '.join(STEPS)}, each once; got {list(steps)}",
        )
    for group in ("after_each", "final"):
        listed = getattr(proto.questionnaires, group)
        for i, q in enumerate(listed):
            if q not in BUILTIN_NAMES:
                raise ProtocolError(
                    path,
                    f"questionnaires.{group}[{i}]",
                    f"unknown questionnaire {q!r}; accepted: {', '.join(BUILTIN_NAMES)}",
                )
            if q in listed[:i]:
                raise ProtocolError(path, f"questionnaires.{group}[{i}]", f"{q!r} is listed twice")


def _check_hypotheses(path: Path, proto: Protocol) -> tuple[Hypothesis, ...]:
    if not proto.hypotheses_raw:
        return ()
    try:
        parsed = parse_hypotheses(list(proto.hypotheses_raw), source=str(path))
    except HypothesisError as exc:
        key, _, problem = str(exc).removeprefix(f"{path}: ").partition(": ")
        raise ProtocolError(path, key, problem) from None
    asked = set(proto.questionnaires.after_each)
    catalog = builtin_registry()
    measures = [m for m in _measures(catalog) if m[1] in asked]
    known = [m for m, _ in measures] + list(OUTCOME_MEASURES)
    for i, h in enumerate(parsed):
        if h.measure not in known:
            raise ProtocolError(
                path,
                f"hypotheses[{i}].measure",
                f"{h.measure!r} is no measure of this protocol's questionnaires or outcomes; "
                f"accepted: {', '.join(known)}",
            )
        for key, c in [("condition", h.condition), *(("vs", v) for v in h.vs or ())]:
            if c not in proto.condition_names:
                raise ProtocolError(
                    path,
                    f"hypotheses[{i}].{key}",
                    f"condition {c!r} is not in the protocol's conditions: "
                    f"{', '.join(proto.condition_names)}",
                )
    return parsed


def _measures(registry: Any) -> list[tuple[str, str]]:
    """(measure, questionnaire) of every measure the questionnaires of `registry` score."""
    from analysis import measure_catalog

    cat = measure_catalog(registry)
    return list(zip(cat["measure"].astype(str), cat["questionnaire"].astype(str)))


def _check_simulation(path: Path, simulation: Mapping[str, Any]) -> None:
    try:
        simulated = importlib.import_module("study.simulated")
    except ModuleNotFoundError:
        return  # the simulated participants are not installed: nothing to check against
    try:
        simulated.SimulationParams.from_mapping(simulation)
    except ValueError as exc:
        # the parameters' own errors name simulation.<key>
        key, _, problem = str(exc).partition(": ")
        if not (key.startswith("simulation") and problem):
            key, problem = "simulation", str(exc)
        raise ProtocolError(path, key, problem) from None


def _check_projector(path: Path, block: ProjectorBlock | None) -> None:
    """The calibration by the projector view's own rules (a rigid pose, square pixels, the
    principal point at the image centre), errors naming ``projector.<key>``."""
    if block is None:
        return
    from interfaces.web.projector import ProjectorConfig

    try:
        ProjectorConfig.from_mapping(block.mapping(), where="projector")
    except ValueError as exc:
        problem = str(exc)
        while problem.startswith("projector: "):
            problem = problem.removeprefix("projector: ")
        problem = problem.replace("camera T_world_camera", "T_world_projector")
        named = [
            n
            for n in ("T_world_projector", "K", "width", "height")
            if re.search(rf"\b{n}\b", problem)
        ]
        key = f"projector.{named[0]}" if named else "projector"
        raise ProtocolError(path, key, problem) from None
