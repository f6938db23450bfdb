"""``hds-pbd task build``: a task directory from a task model file, deterministic for a seed."""

import json

import numpy as np
import pytest

from hds_pbd.cli import main
from hds_pbd.contact.formations import NO_CONTACT_ID, SEATED_ID, catalogue_from_json
from hds_pbd.contact.geometry import TaskGeometry
from hds_pbd.contact.task_build import BUILD_FILE, FILES, read_task_directory
from hds_pbd.errors import InputError
from hds_pbd.task import load_task
from hds_pbd.task_model import bundled_task_model_path, load_task_model

PEG = str(bundled_task_model_path("peg_in_hole"))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def peg_task():
    return load_task_model(PEG)


def test_two_builds_with_one_seed_are_identical_and_complete(tmp_path, capsys, peg_task):
    dirs = [tmp_path / "a", tmp_path / "b"]
    for d in dirs:
        code, out, err = run(capsys, "task", "build", PEG, "--out", str(d), "--seeds", "2")
        assert code == 0, err
    names = sorted(str(p.relative_to(dirs[0])) for p in dirs[0].rglob("*") if p.is_file())
    models = ["models/block_left.obj", "models/block_right.obj", "models/fixtures.sdf"]
    assert names == sorted([BUILD_FILE, *FILES.values(), *models, "models/peg.sdf"])
    assert sorted(str(p.relative_to(dirs[1])) for p in dirs[1].rglob("*") if p.is_file()) == names
    for name in names:
        assert (dirs[0] / name).read_bytes() == (dirs[1] / name).read_bytes(), name
    # Progress on stderr (the count as the sampling goes on), the summary on stdout.
    assert "seeded 72/72 primitives: " in err and "grown " in err and ": done" in err
    assert " formations (" in out and "goal: formation 1" in out and "seeded" not in out

    cat = catalogue_from_json(json.loads((dirs[0] / "formations.json").read_text()))
    task = load_task(str(dirs[0] / "task.yaml"))
    assert (task.start, task.goal, task.task_dof) == (NO_CONTACT_ID, SEATED_ID, 3)
    assert set(task.states) == {f.id for f in cat.formations}
    assert set(task.transitions) == set(cat.events)
    g = TaskGeometry(peg_task)
    seated = cat.by_id(SEATED_ID)
    assert seated.label == "seated" and seated.primitives == ("b-bottom", "c-bottom")
    assert bool(g.at_goal(np.array(seated.witness)))
    assert cat.by_id(NO_CONTACT_ID).witness == peg_task.start
    for f in cat.formations[2:]:  # every witness in its formation, in the region
        q = np.array(f.witness)
        on = sorted(g.primitives[i].label for i in np.flatnonzero(g.active(q, cat.tol)))
        assert on == list(f.primitives) and bool(g.in_region(q)), f.label
    assert (dirs[0] / "formations.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    meta = json.loads((dirs[0] / BUILD_FILE).read_text())
    assert meta["model"].endswith("models/peg_in_hole/task_model.yaml")
    assert meta["seed"] == 0 and meta["seeds_per_primitive"] == 2
    assert meta["formations"] == len(cat.formations) and meta["goal_members"][0]
    found = read_task_directory(dirs[0])
    assert found.model == dirs[0] / "task_model.yaml" and found.source == meta["model"]
    assert load_task_model(found.model).goal == peg_task.goal
    assert [str(p.relative_to(dirs[0])) for p in found.models] == meta["models"]
    plant_model = found.plant_model()  # the plant's models, from the directory
    assert plant_model.sources[0] == ("file", str(dirs[0] / "models" / "peg.sdf"))
    assert (plant_model.part_body, plant_model.load_cells) == ("peg_body", ("block",))
    (dirs[1] / "task_model.yaml").write_text("version: 1\n")
    with pytest.raises(InputError, match="changed since the build") as e:
        read_task_directory(dirs[1])
    assert e.value.field == "model_sha256" and e.value.source.endswith(BUILD_FILE)
    # A directory built before the plant's models were written reads, but makes no plant.
    (dirs[0] / BUILD_FILE).write_text(json.dumps({k: v for k, v in meta.items() if k != "models"}))
    with pytest.raises(InputError, match="holds no plant models") as e:
        read_task_directory(dirs[0]).plant_model()
    assert e.value.field == "models"


def test_another_seed_samples_otherwise(tmp_path, capsys):
    for seed in ("0", "1"):
        args = ["task", "build", PEG, "--out", str(tmp_path / seed), "--seeds", "1"]
        assert run(capsys, *args, "--seed", seed)[0] == 0
    a, b = ((tmp_path / s / "formations.json").read_bytes() for s in "01")
    assert a != b


def test_errors_name_the_file_line_key_and_value(tmp_path, capsys):
    text = open(PEG, encoding="utf-8").read()
    lifted = "pose: [0.0, 0.010, 1.5707963267948966, 0.0]"
    assert lifted in text
    model = tmp_path / "lifted.yaml"
    model.write_text(text.replace(lifted, "pose: [0.0, 0.005, 1.5707963267948966, 0.0]"))
    line = next(i for i, s in enumerate(model.read_text().splitlines(), 1) if "0.005, 1.57" in s)
    code, out, err = run(capsys, "task", "build", str(model), "--out", str(tmp_path / "o"))
    assert code == 2 and out == ""
    assert f"{model}:{line}: goal.pose = [0.0, 0.005, 1.5707963267948966, 0.0]: " in err
    assert "not a contact formation: no contact within 0.01 mm" in err
    model.write_text(text.replace(lifted, "pose: [0.0, 0.011, 1.5707963267948966, 0.0]"))
    code, _, err = run(capsys, "task", "build", str(model), "--out", str(tmp_path / "o"))
    assert code == 2 and "the part penetrates a fixture by 1 mm" in err
    model.write_text(text.replace("friction: 0.3", "friction: -0.3", 1))
    code, _, err = run(capsys, "task", "build", str(model), "--out", str(tmp_path / "o"))
    assert code == 2 and f"{model}:" in err and "part.material.friction = -0.3" in err
    code, _, err = run(capsys, "task", "build", PEG, "--out", str(tmp_path / "o"), "--seeds", "0")
    assert code == 2 and "--seeds = '0': must be in [1, 100000]" in err
    code, _, err = run(capsys, "task", "build", str(tmp_path / "none.yaml"), "--out", "o")
    assert code == 2 and "none.yaml" in err


def test_plan_takes_a_built_task_directory(tmp_path, capsys):
    import networkx as nx

    d = tmp_path / "peg"
    # 5 seeds a primitive: the smallest sampling here whose goal has an event into it.
    assert run(capsys, "task", "build", PEG, "--out", str(d), "--seeds", "5")[0] == 0
    task = load_task(str(d / "task.yaml"))
    graph = nx.DiGraph(list(task.transitions))
    path = nx.shortest_path(graph, task.start, task.goal)
    demos = tmp_path / "demos.csv"
    rows = [f"d1,{k},{s},{'' if k == 0 else 0.05}" for k, s in enumerate(path)]
    demos.write_text("demo,step,state,length\n" + "\n".join(rows) + "\n")
    code, out, err = run(capsys, "plan", str(demos), "--task", str(d), "--json")
    assert code == 0, err
    assert json.loads(out)["path"] == path  # the one demonstrated path, over the peg's graph
    # A directory that is no built task is refused, naming its build file.
    code, out, err = run(capsys, "plan", str(demos), "--task", str(tmp_path))
    assert code == 2 and "build.json" in err
