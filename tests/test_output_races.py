"""An output that appears while a command runs is never replaced without --force (the final rename refuses it).

Existence is checked before the work starts; another program may make the file meanwhile. The last step
refuses an existing target in one atomic step, keeps the complete result beside it and says so in one line.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import snake_statics_core.io.outputs as outputs
from snake_statics_core.cli.parser import main
from snake_statics_core.errors import OutputError
from snake_statics_core.io.outputs import atomic_directory, atomic_output, check_output, kept_name, output_group

from .conftest import ROOT, config

ROBOT = str(config("experiment_12link"))
RECORDING = ROOT / "msg_examples" / "recordings" / "turning_base"
THEIRS = "another program's file\n"


def _theirs_appear_at_the_end(monkeypatch, make=lambda target: target.write_text(THEIRS)) -> list[Path]:
    """Every output's target is made by "another program" once its result is complete (after every check,
    before the final rename)."""
    made: list[Path] = []
    settle = outputs._settle

    def appearing(rename, discard, target):
        make(Path(target))
        made.append(Path(target))
        settle(rename, discard, target)

    monkeypatch.setattr(outputs, "_settle", appearing)
    return made


def test_a_file_that_appears_is_kept_and_the_result_kept_beside_it(tmp_path):
    out = tmp_path / "out.csv"
    with pytest.raises(OutputError, match=r"--output .*out.csv appeared while the command ran and is not replaced"):
        with output_group():
            check_output(out, what="--output")
            with atomic_output(out) as tmp:
                tmp.write_text("the result\n")
            out.write_text(THEIRS)                   # made while the result waits for the group's end
    assert out.read_text() == THEIRS
    kept = kept_name(out)
    assert kept.name == f"out.new-{__import__('os').getpid()}.csv" and kept.read_text() == "the result\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out.csv", kept.name])


def test_with_force_the_file_that_appeared_is_replaced(tmp_path):
    out = tmp_path / "out.csv"
    with output_group():
        check_output(out, what="--output", force=True)
        with atomic_output(out) as tmp:
            tmp.write_text("the result\n")
        out.write_text(THEIRS)
    assert out.read_text() == "the result\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_outside_a_group_and_unchecked_an_existing_file_is_not_replaced(tmp_path):
    out = tmp_path / "never_checked.txt"
    with pytest.raises(OutputError, match="appeared while the command ran"):
        with atomic_output(out) as tmp:
            tmp.write_text("the result\n")
            out.write_text(THEIRS)
    assert out.read_text() == THEIRS and kept_name(out).read_text() == "the result\n"


def test_a_directory_that_appears_is_not_replaced_even_after_the_last_check(tmp_path, monkeypatch):
    """An empty directory made after the last existence check: a plain rename would replace it; the rename
    itself refuses it (the check is made blind here, as a race would make it)."""
    out = tmp_path / "recording"
    with pytest.raises(OutputError, match="appeared while the command ran"):
        with output_group():
            with atomic_directory(out) as tmp:
                tmp.mkdir()
                (tmp / "metadata.yaml").write_text("complete\n")
            out.mkdir()                              # appeared meanwhile, empty
            real_exists = Path.exists
            monkeypatch.setattr(Path, "exists", lambda self: False if self == out else real_exists(self))
    assert out.is_dir() and list(out.iterdir()) == []
    assert (kept_name(out) / "metadata.yaml").read_text() == "complete\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["recording", kept_name(out).name])


@pytest.mark.parametrize("command", ["solve", "urdf", "replay"])
def test_a_commands_output_that_appears_is_one_error_line_and_stays(command, tmp_path, capsys, monkeypatch):
    data = tmp_path / "in.csv"
    data.write_text("tension_1,tension_2,tension_3,tension_4\n0.98,0.98,0.98,1.96\n1,1,1,2\n", encoding="utf-8")
    out = tmp_path / "out.csv"
    argv = {"solve": ["solve", "--config", ROBOT, "--input", str(data), "--output", str(out)],
            "urdf": ["urdf", "--config", ROBOT, "--output", str(out)],
            "replay": ["replay", str(RECORDING), "--config", ROBOT, "--out", str(tmp_path / "rec"), "--csv",
                       str(out)]}[command]
    made = _theirs_appear_at_the_end(monkeypatch)
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 1 and err.startswith("error: ") and err.count("\n") == 1, err
    assert "appeared while the command ran and is not replaced" in err and "is kept as" in err, err
    for target in made:
        assert target.read_text() == THEIRS                 # every one of them stays as the other program made it
        assert kept_name(target).exists()
    assert out in made
    monkeypatch.undo()
    assert main([*argv[:-1], str(tmp_path / "again.csv")] if command != "replay" else
                [*argv[:4], "--out", str(tmp_path / "rec2"), "--csv", str(tmp_path / "again.csv")]) == 0
    assert kept_name(out).read_bytes() == (tmp_path / "again.csv").read_bytes()   # the result, whole


def test_a_commands_output_that_appears_is_replaced_with_force(tmp_path, capsys, monkeypatch):
    out = tmp_path / "robot.urdf"
    _theirs_appear_at_the_end(monkeypatch)
    assert main(["urdf", "--config", ROBOT, "--output", str(out), "--force"]) == 0, capsys.readouterr().err
    assert out.read_text().startswith("<?xml") and not kept_name(out).exists()


@pytest.mark.parametrize("way", ["renameat2", "hard_link", "neither"])
def test_every_way_of_the_final_rename_refuses_an_existing_target(way, tmp_path, monkeypatch):
    """renameat2(RENAME_NOREPLACE); without it a hard link and an unlink; on a file system with neither, a
    check just before the rename."""
    import errno
    if way == "renameat2" and outputs._RENAMEAT2 is None:
        pytest.skip("this C library has no renameat2")
    if way != "renameat2":
        monkeypatch.setattr(outputs, "_RENAMEAT2", None)
    if way == "neither":
        def no_links(*args, **kwargs):
            raise OSError(errno.EPERM, "Operation not permitted")
        monkeypatch.setattr(outputs.os, "link", no_links)
    src, dst = tmp_path / "src", tmp_path / "dst"
    src.write_text("new\n")
    dst.write_text(THEIRS)
    with pytest.raises(FileExistsError):
        outputs._rename_new(src, dst)
    assert dst.read_text() == THEIRS and src.read_text() == "new\n"
    dst.unlink()
    outputs._rename_new(src, dst)
    assert dst.read_text() == "new\n" and not src.exists()
