"""Scenario files read with Drake's ``yaml_load_typed``: defaults, and errors that name
the file, the line, the key and the value."""

import dataclasses as dc

import pytest

from hds_pbd.errors import InputError
from hds_pbd.station.scenario import EXECUTION_SCENARIOS, ExecutionConfig, load_execution_config
from hds_pbd.typed_yaml import load_typed


def test_every_bundled_execution_scenario_loads_with_the_defaults_for_what_it_leaves_out():
    import yaml

    names = yaml.safe_load(EXECUTION_SCENARIOS.read_text())
    for name, entry in names.items():
        config = load_execution_config(name)
        assert dc.replace(ExecutionConfig(), **entry) == config, name


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("  stuck_s: abc\n", r":3: quick\.stuck_s = 'abc': must be a number"),
        ("  max_restarts: 2.5\n", r":3: quick\.max_restarts = 2\.5: must be a whole number"),
        ("  localise: 1\n", r":3: quick\.localise = 1: must be true or false"),
        ("  monitor: [1, 2]\n", r":3: quick\.monitor = '\[1, 2\]': must be text, not a list"),
        ("  speed: 2\n", r":3: quick\.speed: unknown field \(known: check_s, "),
    ],
)
def test_a_bad_execution_scenario_names_file_line_key_and_value(tmp_path, text, expected):
    path = tmp_path / "execution.yaml"
    path.write_text("quick:\n  time_limit_s: 5.0\n" + text)
    with pytest.raises(InputError, match=expected) as e:
        load_execution_config("quick", path)
    assert str(e.value).startswith(str(path))


def test_an_empty_scenario_is_the_defaults_and_overrides_are_checked(tmp_path):
    path = tmp_path / "execution.yaml"
    path.write_text("plain:\nother: {stuck_s: 3.0}\n")
    assert load_execution_config("plain", path) == ExecutionConfig()
    assert load_execution_config("other", path, goal_hold_s=0.5).goal_hold_s == 0.5
    with pytest.raises(InputError, match=r"other\.speed: unknown field"):
        load_execution_config("other", path, speed=1.0)
    path.write_text("plain: 3\n")
    with pytest.raises(InputError, match="plain: must be a mapping of fields"):
        load_execution_config("plain", path)


def test_load_typed_reads_a_dataclass_and_locates_drakes_errors():
    @dc.dataclass
    class Inner:
        gain: float = 1.0

    @dc.dataclass
    class Outer:
        name: str = "a"
        inner: Inner = dc.field(default_factory=Inner)

    assert load_typed(Outer, "inner: {gain: 2}\n", "f.yaml") == Outer(inner=Inner(2.0))
    with pytest.raises(InputError, match=r"f\.yaml:2: inner = '\{gain: x\}': must be a number"):
        load_typed(Outer, "name: b\ninner: {gain: x}\n", "f.yaml")
    with pytest.raises(InputError, match=r"f\.yaml:1: inner = .*: unknown key 'k'"):
        load_typed(Outer, "inner: {k: 1}\n", "f.yaml")
    with pytest.raises(InputError, match=r"f\.yaml:2: broken YAML"):
        load_typed(Outer, "inner: [\n", "f.yaml")
