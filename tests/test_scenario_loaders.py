"""Scenario files read with Drake's ``yaml_load_typed``: defaults, and errors that name
the file, the line, the key and the value."""

import dataclasses as dc
import math

import numpy as np
import pytest

from hds_pbd.errors import InputError
from hds_pbd.station.scenario import EXECUTION_SCENARIOS, Scenario, load_scenario
from hds_pbd.typed_yaml import load_typed

# Every field of the run's settings with its default, as they were before the tree, and
# what each bundled scenario set (hds_pbd/data/scenarios/execution.yaml before it nested).
FLAT_DEFAULTS = {
    "plant": "scorbot_weld",
    "monitor": "learned",
    "monitor_period_s": 0.005,
    "planner_period_s": 0.005,
    "dec_period_s": 0.005,
    "controller_period_s": 0.005,
    "speed_scale": 0.5,
    "time_limit_s": 60.0,
    "goal_hold_s": 1.0,
    "stuck_s": 12.0,
    "stall_s": 2.0,
    "confirm_s": 0.2,
    "undemonstrated": "witness",
    "max_force_n": 40.0,
    "exploration": False,
    "cost_model": "path-length",
    "check_s": 0.01,
    "failure_factor": 4.0,
    "reach_m": 0.01,
    "compression_gain": 600.0,
    "restart_s": 8.0,
    "max_restarts": 2,
    "localise": True,
}
BUNDLED = {
    "default": {"plant": "scorbot_weld", "monitor": "learned", "compression_gain": 600.0},
    "quick": {"plant": "scorbot_weld", "time_limit_s": 20.0, "goal_hold_s": 0.5, "stuck_s": 8.0},
    "paper": {"restart_s": math.inf, "localise": False, "compression_gain": 0.0},
    "imperfect": {"plant": "scorbot_imperfect"},
}
SECTIONS = {
    "periods": ("monitor_period_s", "planner_period_s", "dec_period_s", "controller_period_s"),
    "process_monitor": ("monitor", "localise"),
    "planner": (
        "cost_model",
        "exploration",
        "failure_factor",
        "confirm_s",
        "restart_s",
        "max_restarts",
    ),
    "controller": ("speed_scale", "stall_s", "undemonstrated", "reach_m", "compression_gain"),
    "run": ("time_limit_s", "goal_hold_s", "stuck_s", "max_force_n", "check_s"),
}


def _flat(scenario: Scenario) -> dict:
    """Field name -> value over the whole tree (the perturbations left out)."""
    out = {}
    for f in dc.fields(scenario):
        value = getattr(scenario, f.name)
        if dc.is_dataclass(value) and f.name in SECTIONS:
            out.update({g.name: getattr(value, g.name) for g in dc.fields(value)})
        elif f.name != "perturbations":
            out[f.name] = value
    return out


def test_every_bundled_scenario_loads_with_the_values_it_had():
    import yaml

    assert set(yaml.safe_load(EXECUTION_SCENARIOS.read_text())) == set(BUNDLED)
    assert _flat(Scenario()) == FLAT_DEFAULTS
    for name, entry in BUNDLED.items():
        assert _flat(load_scenario(name)) == {**FLAT_DEFAULTS, **entry}, name


def test_each_field_is_in_one_section_under_its_old_name():
    assert {
        name: tuple(f.name for f in dc.fields(getattr(Scenario(), name))) for name in SECTIONS
    } == SECTIONS
    names = [n for fields in SECTIONS.values() for n in fields] + ["plant"]
    assert sorted(names) == sorted(FLAT_DEFAULTS)  # each once: a flat name finds its place
    assert not set(names) & set(SECTIONS)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("time_limit_s", 3.0),
        ("monitor_period_s", 0.01),
        ("localise", False),
        ("max_restarts", 0),
        ("stall_s", 1.5),
        ("plant", "scorbot_imperfect"),
    ],
)
def test_a_flat_override_reaches_its_section(field, value):
    scenario = load_scenario("quick", **{field: value})
    assert _flat(scenario) == {**_flat(load_scenario("quick")), field: value}
    section = next((s for s, fields in SECTIONS.items() if field in fields), None)
    held = getattr(scenario, section) if section else scenario
    assert getattr(held, field) == value


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("    stuck_s: abc\n", r":4: quick\.run\.stuck_s = 'abc': must be a number"),
        (
            "  planner:\n    max_restarts: 2.5\n",
            r":5: quick\.planner\.max_restarts = 2\.5: must be a whole number",
        ),
        (
            "  process_monitor: {localise: 1}\n",
            r":4: quick\.process_monitor\.localise = 1: must be true or false",
        ),
        (
            "  process_monitor:\n    monitor: [1, 2]\n",
            r":5: quick\.process_monitor\.monitor = '\[1, 2\]': must be text, not a list",
        ),
        ("    speed: 2\n", r":4: quick\.run\.speed: unknown field \(known: check_s, goal_hold_s, "),
        ("  speed: 2\n", r":4: quick\.speed: unknown field \(known: controller, periods, "),
        ("  planner: 3\n", r":4: quick\.planner = 3: must be a mapping of fields"),
        # A field out of its section: the message says where it belongs.
        (
            "  stuck_s: 3.0\n",
            r":4: quick\.stuck_s: misplaced: it belongs in section run \(quick\.run\.stuck_s\)",
        ),
        (
            "    stall_s: 3.0\n",
            r":4: quick\.run\.stall_s: misplaced: it belongs in section controller "
            r"\(quick\.controller\.stall_s\)",
        ),
        (
            "    plant: scorbot_weld\n",
            r":4: quick\.run\.plant: misplaced: it belongs in the scenario's top level "
            r"\(quick\.plant\)",
        ),
    ],
)
def test_a_bad_execution_scenario_names_file_line_key_and_value(tmp_path, text, expected):
    path = tmp_path / "execution.yaml"
    path.write_text("quick:\n  run:\n    time_limit_s: 5.0\n" + text)
    with pytest.raises(InputError, match=expected) as e:
        load_scenario("quick", path)
    assert str(e.value).startswith(str(path))


def test_an_empty_scenario_is_the_defaults_and_overrides_are_checked(tmp_path):
    path = tmp_path / "execution.yaml"
    path.write_text("plain:\nother: {run: {stuck_s: 3.0}}\n")
    assert load_scenario("plain", path) == Scenario()
    run = load_scenario("other", path, goal_hold_s=0.5).run
    assert (run.stuck_s, run.goal_hold_s) == (3.0, 0.5)
    with pytest.raises(InputError, match=r"other\.speed: unknown field \(known: check_s, "):
        load_scenario("other", path, speed=1.0)
    with pytest.raises(InputError, match=r"other\.run: unknown field"):
        load_scenario("other", path, run=None)  # a section is set field by field
    path.write_text("plain: 3\n")
    with pytest.raises(InputError, match="plain: must be a mapping of fields"):
        load_scenario("plain", path)


def test_load_typed_reads_a_dataclass_and_locates_drakes_errors():
    @dc.dataclass
    class Inner:
        gain: float = 1.0

    @dc.dataclass
    class Outer:
        name: str = "a"
        inner: Inner = dc.field(default_factory=Inner)

    assert load_typed(Outer, "inner: {gain: 2}\n", "f.yaml") == Outer(inner=Inner(2.0))
    with pytest.raises(InputError, match=r"f\.yaml:2: inner\.gain = 'x': must be a number"):
        load_typed(Outer, "name: b\ninner: {gain: x}\n", "f.yaml")
    with pytest.raises(InputError, match=r"f\.yaml:3: inner\.k: unknown field \(known: gain\)"):
        load_typed(Outer, "inner:\n  gain: 2\n  k: 1\n", "f.yaml")
    with pytest.raises(InputError, match=r"f\.yaml:1: inner = 3: must be a mapping of fields"):
        load_typed(Outer, "inner: 3\n", "f.yaml")
    with pytest.raises(InputError, match=r"f\.yaml:2: broken YAML"):
        load_typed(Outer, "inner: [\n", "f.yaml")


# ------------------------------------------------------------------ perturbation distributions


def _distribution(tmp_path, text):
    from hds_pbd.station.perturbations import load_perturbation_distribution

    path = tmp_path / "perturb.yaml"
    path.write_text(text)
    return load_perturbation_distribution(path)


def test_a_deterministic_distribution_gives_its_value(tmp_path):
    from hds_pbd.station.perturbations import sample_perturbation

    dist = _distribution(
        tmp_path,
        "support_offset_m: !DeterministicVector {value: [0.001, -0.0005]}\n"
        "spring_scale: !Deterministic {value: 1.1}\n"
        "friction_scale: 0.9\n"
        "grasp_offset_m: [0.0002, 0.0]\n",
    )
    for seed in (0, 7):
        p = sample_perturbation(dist, seed)
        assert p.support_offset == (0.001, -0.0005)
        assert (p.spring_scale, p.friction_scale) == (1.1, 0.9)
        assert p.grasp_offset == (0.0002, 0.0, 0.0)  # yaw not perturbed
        assert (p.pose_std, p.force_std, p.seed) == (None, None, seed)


def test_uniform_draws_lie_in_range_and_repeat_for_a_seed(tmp_path):
    from hds_pbd.station.perturbations import sample_perturbation

    dist = _distribution(
        tmp_path,
        "support_offset_m: !UniformVector {min: [-0.002, 0.001], max: [0.0, 0.003]}\n"
        "spring_scale: !Uniform {min: 0.8, max: 1.2}\n",
    )
    draws = [sample_perturbation(dist, seed) for seed in range(100)]
    assert sample_perturbation(dist, 42) == draws[42]
    offsets = np.array([d.support_offset for d in draws])
    assert np.all(offsets[:, 0] >= -0.002) and np.all(offsets[:, 0] <= 0.0)
    assert np.all(offsets[:, 1] >= 0.001) and np.all(offsets[:, 1] <= 0.003)
    springs = np.array([d.spring_scale for d in draws])
    assert springs.min() >= 0.8 and springs.max() <= 1.2 and springs.std() > 0.09
    assert len({d.spring_scale for d in draws}) == 100  # every seed its own draw


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("wind: 3\n", r":1: wind: unknown field \(known: "),
        (
            "spring_scale: !Uniform {min: 0.8, mx: 1.2}\n",
            r":1: spring_scale = .*: unknown key 'mx'",
        ),
        (
            "spring_scale: !Gaussian {mean: 1, stddev: 0.1}\n",
            r"spring_scale = .*: !Gaussian is not",
        ),
        ("spring_scale: abc\n", r":1: spring_scale = 'abc': "),
        ("spring_scale: !Uniform {min: 1.2, max: 0.8}\n", r"spring_scale: needs min <= max"),
        ("support_offset_m: [0.001]\n", r"support_offset_m: needs 2 values, got 1"),
        ("support_offset_m: 0.001\n", r"= 0\.001: must be one of: a list of numbers, !Determ"),
        ("support_offset_m: !UniformVector {min: [0, 0], max: [0.5, 0]}\n", r"max\[0\] = 0\.5"),
        ("force_std: -1\n", r"force_std = -1\.0: needs a number >= 0"),
    ],
)
def test_a_bad_perturbation_file_names_file_key_and_value(tmp_path, text, expected):
    with pytest.raises(InputError, match=expected) as e:
        _distribution(tmp_path, text)
    assert str(e.value).startswith(str(tmp_path / "perturb.yaml"))


def test_the_old_uniform_form_is_refused_with_the_text_to_write(tmp_path):
    with pytest.raises(InputError, match=r":2: spring_scale: .* write `spring_scale: !Uniform "):
        _distribution(tmp_path, "force_std: 0.1\nspring_scale: {uniform: [0.8, 1.2]}\n")
    message = (
        "support_offset_m: the {uniform: [lo, hi]} form is no longer read; write "
        "`support_offset_m: !UniformVector {min: [-0.002, -0.002], max: [0.002, 0.002]}`"
    )
    with pytest.raises(InputError) as e:
        _distribution(tmp_path, "support_offset_m: {uniform: [-0.002, 0.002]}\n")
    assert str(e.value).endswith(message)


def test_the_bundled_distributions_are_uniform_where_they_were():
    from pydrake.common.schema import Uniform, UniformVector

    from hds_pbd.station.perturbations import load_perturbation_distribution

    dist = load_perturbation_distribution("default")
    assert isinstance(dist.spring_scale, Uniform)
    assert (dist.spring_scale.min, dist.spring_scale.max) == (0.8, 1.2)
    assert isinstance(dist.support_offset_m, UniformVector[2])
    np.testing.assert_array_equal(dist.support_offset_m.max, [0.002, 0.002])


# ------------------------------------------------------------ a scenario's own perturbations

STRESSED = (
    "stressed:\n"
    "  run: {time_limit_s: 90.0}\n"
    "  perturbations:\n"
    "    support_offset_m: !UniformVector {min: [-0.003, -0.003], max: [0.003, 0.003]}\n"
    "    spring_scale: !Uniform {min: 0.6, max: 1.4}\n"
    "    friction_scale: !Deterministic {value: 0.9}\n"
    "    force_std: 0.2\n"
)


def test_a_scenario_reads_and_samples_its_own_perturbations(tmp_path):
    from pydrake.common.schema import Uniform, UniformVector

    from hds_pbd.station.perturbations import PerturbationDistribution, sample_perturbation

    path = tmp_path / "execution.yaml"
    path.write_text(STRESSED)
    scenario = load_scenario("stressed", path)
    assert scenario.run.time_limit_s == 90.0
    dist = scenario.perturbations
    assert isinstance(dist, PerturbationDistribution)
    assert isinstance(dist.spring_scale, Uniform)
    assert (dist.spring_scale.min, dist.spring_scale.max) == (0.6, 1.4)
    assert isinstance(dist.support_offset_m, UniformVector[2])
    assert (dist.grasp_offset_m, dist.pose_std, dist.force_std) == (None, None, 0.2)
    draws = [sample_perturbation(dist, seed) for seed in range(50)]
    assert sample_perturbation(dist, 7) == draws[7]
    springs = np.array([d.spring_scale for d in draws])
    assert springs.min() >= 0.6 and springs.max() <= 1.4 and springs.std() > 0.1
    offsets = np.array([d.support_offset for d in draws])
    assert np.all(np.abs(offsets) <= 0.003) and offsets.std(axis=0).min() > 0.001
    assert {d.friction_scale for d in draws} == {0.9}
    assert all(d.grasp_offset == (0.0, 0.0, 0.0) and d.force_std == 0.2 for d in draws)
    # The bundled scenarios have none; an override sets or clears them.
    assert all(load_scenario(name).perturbations is None for name in BUNDLED)
    assert load_scenario("stressed", path, perturbations=None).perturbations is None
    assert load_scenario("quick", perturbations=dist).perturbations is dist


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("    wind: 3\n", r":4: stressed\.perturbations\.wind: unknown field \(known: force_std, "),
        (
            "    spring_scale: !Uniform {min: 0.8, mx: 1.2}\n",
            r":4: stressed\.perturbations\.spring_scale = .*: unknown key 'mx'",
        ),
        (
            "    spring_scale: !Uniform {min: 1.2, max: 0.8}\n",
            r"execution\.yaml: perturbations\.spring_scale: needs min <= max",
        ),
        (
            "    spring_scale: {uniform: [0.8, 1.2]}\n",
            r":4: stressed\.perturbations\.spring_scale: the \{uniform: \[lo, hi\]\} form is no "
            r"longer read; write `spring_scale: !Uniform \{min: 0\.8, max: 1\.2\}`",
        ),
        (
            "    stall_s: 3.0\n",
            r":4: stressed\.perturbations\.stall_s: misplaced: it belongs in section controller",
        ),
        (
            "  spring_scale: 1.1\n",
            r":5: stressed\.spring_scale: misplaced: it belongs in section perturbations "
            r"\(stressed\.perturbations\.spring_scale\)",
        ),
    ],
)
def test_a_bad_inline_distribution_names_file_line_and_key(tmp_path, text, expected):
    path = tmp_path / "execution.yaml"
    body = "stressed:\n  run: {time_limit_s: 90.0}\n  perturbations:\n"
    if text.startswith("    "):
        path.write_text(body + text)
    else:  # a key of the scenario itself
        path.write_text(body + "    force_std: 0.2\n" + text)
    with pytest.raises(InputError, match=expected) as e:
        load_scenario("stressed", path)
    assert str(e.value).startswith(str(path))
