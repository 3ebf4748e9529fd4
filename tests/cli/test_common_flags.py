"""One way to say each thing: every subcommand's parser is walked and its common flags checked."""

import argparse

import pytest

from rangetrack.cli import build_parser, main
from rangetrack.cli._tracking import VARIANTS
from rangetrack.tracker import TrackerConfig
from rangetrack.tracker.config import PRESETS


def _subcommands():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sorted(sub.choices.items())


SUBCOMMANDS = _subcommands()


def _visible(p):
    return {s for a in p._actions if a.help != argparse.SUPPRESS for s in a.option_strings}


def _action(p, flag):
    return next((a for a in p._actions if flag in a.option_strings), None)


@pytest.mark.parametrize("name,p", SUBCOMMANDS, ids=[n for n, _ in SUBCOMMANDS])
def test_common_flags(name, p):
    visible = _visible(p)
    # --quiet and --no-progress after every command
    assert {"-q", "--quiet", "--no-progress"} <= visible
    # every output is -o/--output; the old spellings are accepted but not shown
    assert not visible & {"--out", "--output-dir", "--workers"}, name
    writes = p.get_default("_writes")
    for dest in writes:
        shown = [a for a in p._actions if a.dest == dest and a.help != argparse.SUPPRESS]
        if dest == "output":
            assert [set(a.option_strings) for a in shown] == [{"-o", "--output"}], name
    # --frames is a number of frames everywhere; a range is --range
    frames = _action(p, "--frames")
    if frames is not None and frames.help != argparse.SUPPRESS:
        assert ":" not in (frames.metavar or "") and "range" not in frames.help.split("(")[0], name
    # a fixed set of values is validated (argparse's choices, or the command's one-line check)
    variant = _action(p, "--variant")
    if variant is not None:
        assert variant.choices or variant.metavar == "|".join(PRESETS), name
    # every command that reads a recording takes --intrinsics
    if "sequence" in p.get_default("_reads"):
        assert "--intrinsics" in visible, name


def test_variants_are_the_presets_and_the_detector():
    assert tuple(VARIANTS) == (*PRESETS, "detector")
    for name in PRESETS:
        assert isinstance(TrackerConfig.preset(name), TrackerConfig)
    with pytest.raises(ValueError, match="body-part detector alone"):
        TrackerConfig.preset("detector")
    live = dict(SUBCOMMANDS)["live"]
    assert _action(live, "--variant").metavar == "full|aicp"
    for name in ("track", "eval"):
        assert tuple(_action(dict(SUBCOMMANDS)[name], "--variant").choices) == VARIANTS


@pytest.mark.parametrize("argv,dest,value", [
    (["train-detector", "--out", "m.npz"], "output", "m.npz"),
    (["experiments", "--data", "d", "--out", "r"], "output", "r"),
    (["demo", "--output-dir", "o"], "output", "o"),
    (["synth", "--benchmark", "b", "--workers", "3"], "jobs", "3"),
    (["view", "s.npz", "-o", "v.png", "--frames", "1:3"], "range", "1:3"),
    (["view", "s.npz", "-o", "v.png", "--range", "1:3"], "range", "1:3"),
    (["track", "s.npz", "-o", "t.npz", "--quiet"], "quiet", True),
    (["--quiet", "track", "s.npz", "-o", "t.npz"], "quiet", True),
    (["track", "s.npz", "-o", "t.npz", "--no-progress"], "no_progress", True),
])
def test_old_and_new_spellings(argv, dest, value):
    assert getattr(build_parser().parse_args(argv), dest) == value


def test_quiet_not_given_is_false():
    args = build_parser().parse_args(["track", "s.npz", "-o", "t.npz"])
    assert not getattr(args, "quiet", False) and not getattr(args, "no_progress", False)


def test_a_required_output_given_by_its_old_spelling_or_missing(tmp_path, capsys):
    assert main(["train-detector", "--frames", "0"]) == 2
    assert capsys.readouterr().err.strip() == "rangetrack: error: -o: missing, expected -o MODEL.npz"
    assert main(["train-detector", "--out", str(tmp_path / "m.npz"), "--frames", "0"]) == 2
    assert "--frames: 0, expected at least 1" in capsys.readouterr().err  # (got past the output)


@pytest.mark.parametrize("argv,message", [
    (["live", "--camera", "k4a", "--variant", "fast"], "--variant: 'fast', expected full or aicp"),
    (["synth", "--motion", "wave", "--sensor", "lidar", "-o", "x.npz"], "expected kinect, tof, kinect-v2, realsense or realsense-d455"),
    (["experiments", "--data", "d", "-o", "r", "--split", "train"], "--split: 'train', expected test or tune"),
])
def test_values_are_validated_in_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_frames_is_a_count(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["live", "--camera", "k4a", "--frames", "1:5"])
    assert exc.value.code == 2
    assert "expected a number of frames (1 or more), got '1:5'; a range of frames is --range A:B" in capsys.readouterr().err
