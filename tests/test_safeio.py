"""Atomic writes, output checks, the directory lock and the bounded readers."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from hds_pbd.errors import InputError
from hds_pbd.limits import RANGES, check_count, check_range
from hds_pbd.safeio import (
    MAX_YAML_ALIASES,
    DirLock,
    LineAppender,
    atomic_write,
    check_output_dir,
    check_output_file,
    load_yaml,
    read_bounded,
    read_text,
    write_text_atomic,
)


def test_atomic_write_replaces_whole_and_leaves_the_old_file_on_failure(tmp_path):
    out = tmp_path / "a.txt"
    write_text_atomic(out, "old\n")
    with pytest.raises(RuntimeError):
        with atomic_write(out) as f:
            f.write("half")
            raise RuntimeError("disk full")
    assert out.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]  # no temporary left
    write_text_atomic(out, "new\n")
    assert out.read_text() == "new\n"
    mask = os.umask(0)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask  # as open() would have made it


def test_line_appender_writes_whole_lines(tmp_path):
    out = tmp_path / "rows.csv"
    with LineAppender(out) as app:
        app.append("a,b")
        app.append("c,d\n")
    assert out.read_text() == "a,b\nc,d\n"


@pytest.mark.parametrize(
    "name, message",
    [("", "empty file name"), ("sub/", "is a directory"), ("nodir/x.csv", "does not exist")],
)
def test_check_output_file_refuses(tmp_path, name, message):
    (tmp_path / "sub").mkdir()
    path = "" if not name else str(tmp_path / name) + ("/" if name.endswith("/") else "")
    with pytest.raises(InputError, match=message):
        check_output_file(path, "--out")


def test_check_output_file_refuses_an_input_and_a_device(tmp_path, monkeypatch):
    src = tmp_path / "r.csv"
    src.write_text("x\n")
    with pytest.raises(InputError, match="is also an input"):
        check_output_file(str(src), "--out", inputs=[str(src)])
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match="is also an input"):  # the same file, spelled apart
        check_output_file(str(tmp_path / "." / "r.csv"), "--out", inputs=["r.csv"])
    with pytest.raises(InputError, match="is also an input"):  # not there yet: by its name
        check_output_file("./new.csv", "--out", inputs=[str(tmp_path / "new.csv")])
    with pytest.raises(InputError, match="not a regular file"):
        check_output_file("/dev/null", "--out")
    with pytest.raises(InputError, match="must end in"):
        check_output_file(str(tmp_path / "g.jpg"), "--plot", suffixes=(".png", ".svg"))


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_check_output_dir_refuses_a_read_only_directory(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(InputError, match="cannot write"):
            check_output_file(str(ro / "x.csv"), "--out")
    finally:
        ro.chmod(0o700)


def test_check_output_dir(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(InputError, match="not a directory"):
        check_output_dir(str(tmp_path / "f"), "--out")
    with pytest.raises(InputError, match="empty directory name"):
        check_output_dir("", "--out")
    assert check_output_dir(str(tmp_path / "new" / "deep"), "--out").is_dir()


def test_dir_lock_refuses_a_live_owner_and_takes_over_a_stale_one(tmp_path):
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (tmp_path / DirLock.NAME).write_text(f"{child.pid}\n")
        with pytest.raises(InputError, match=f"pid {child.pid}"):
            DirLock(tmp_path).acquire()
    finally:
        child.kill()
        child.wait()
    with DirLock(tmp_path) as lock:  # its owner is gone: taken over
        assert lock.path.read_text().strip() == str(os.getpid())
    assert not (tmp_path / DirLock.NAME).exists()


def test_read_bounded_refuses_devices_directories_and_big_files(tmp_path):
    with pytest.raises(InputError, match="not a regular file"):
        read_bounded("/dev/zero")
    with pytest.raises(InputError, match="is a directory"):
        read_text(str(tmp_path))
    big = tmp_path / "big.csv"
    big.write_bytes(b"x" * 101)
    with pytest.raises(InputError, match="more than the 100"):
        read_bounded(big, limit=100)


def test_yaml_refuses_alias_bombs_depth_list_keys_and_duplicates():
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
        for p, c in zip("abcdefgh", "bcdefghi")
    )
    with pytest.raises(InputError, match="expands to more than"):
        load_yaml(bomb, "bomb.yaml")
    many = "a: &a 1\nb: [" + ", ".join(["*a"] * (MAX_YAML_ALIASES + 1)) + "]\n"
    with pytest.raises(InputError, match="aliases"):
        load_yaml(many, "many.yaml")
    with pytest.raises(InputError, match="nested deeper"):
        load_yaml("[" * 5000 + "]" * 5000, "deep.yaml")
    with pytest.raises(InputError, match="a key must be a plain value"):
        load_yaml("[a, b]: 1\n", "k.yaml")
    with pytest.raises(InputError, match=r"dup.yaml:3: x: key repeated \(first on line 1\)"):
        load_yaml("x: 1\ny: 2\nx: 3\n", "dup.yaml")
    assert load_yaml("a: &a {b: 1}\nc: *a\n", "ok.yaml") == {"a": {"b": 1}, "c": {"b": 1}}


def test_limits_state_their_range():
    assert check_range(0.2, "force_std") == 0.2
    with pytest.raises(InputError, match=r"must be in \[0, 100\] N"):
        check_range(1e300, "force_std", field="force_std")
    with pytest.raises(InputError, match="must be finite"):
        check_range(float("nan"), "force_std")
    with pytest.raises(InputError, match="not a number"):
        check_range(True, "force_std")
    with pytest.raises(InputError, match=r"must be in \[1, 10\]"):
        check_count("11", "--trials", 1, 10)
    assert set(RANGES) >= {"spring_scale", "friction_scale", "support_offset_m", "seed"}


def test_docs_limits_states_every_range_of_the_table():
    from pathlib import Path

    doc = (Path(__file__).resolve().parent.parent / "docs" / "limits.md").read_text()
    rows = {ln.split("|")[1].strip(): ln for ln in doc.splitlines() if ln.startswith("| `")}
    assert set(rows) == {f"`{name}`" for name in RANGES}
    for name, rng in RANGES.items():
        assert rows[f"`{name}`"].endswith(f"| {rng.text()} |"), name


def test_docs_limits_states_the_counts():
    from pathlib import Path

    from hds_pbd.limits import (
        MAX_EPOCHS,
        MAX_SEEDS_PER_PRIMITIVE,
        MAX_SEEDS_PER_SKETCH,
        MAX_TRIALS,
        MAX_WORKERS,
    )

    doc = " ".join(
        (Path(__file__).resolve().parent.parent / "docs" / "limits.md").read_text().split()
    )
    assert f"`experiment --trials` is at most {MAX_TRIALS:,} per path" in doc
    assert f"`--workers` at most {MAX_WORKERS} " in doc
    assert f"`task build --seeds` at most {MAX_SEEDS_PER_PRIMITIVE:,} per primitive" in doc
    assert f"`task train-monitor --seeds` at most {MAX_SEEDS_PER_SKETCH:,} per sketch" in doc
    assert f"its `--epochs` at most {MAX_EPOCHS:,} and `--jobs` at most {MAX_WORKERS} " in doc


def test_reading_a_small_file_allocates_little_and_the_limit_is_documented(tmp_path):
    import tracemalloc
    from pathlib import Path

    from hds_pbd.safeio import MAX_INPUT_BYTES

    small = tmp_path / "s.csv"
    small.write_bytes(b"x" * 1000)
    tracemalloc.start()
    try:
        assert read_bounded(small) == b"x" * 1000
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 4 * 2**20  # not the limit's 64 MiB up front
    doc = (Path(__file__).resolve().parent.parent / "docs" / "limits.md").read_text()
    assert f"of at most\n  {MAX_INPUT_BYTES // 2**20} MiB" in doc
