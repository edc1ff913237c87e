"""`haptic-guide review`: clear errors for bad input; the web viewer on 127.0.0.1."""

from __future__ import annotations

import argparse
import urllib.parse
import urllib.request
from pathlib import Path

import pytest
import rerun as rr

from app.cli import review as review_cli
from app.telemetry import review
from app.telemetry.sinks import open_telemetry
from tests.support.net import assert_loopback_only, wait_for
from tests.support.recordings import SETTINGS, synthetic


def parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="haptic-guide")
    review_cli.add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["review", *argv])


@pytest.fixture
def recording(tmp_path: Path) -> Path:
    path = tmp_path / "session.rrd"
    with open_telemetry(record=path, settings=SETTINGS) as tel:
        tel.extend(synthetic(400))
    return path


def bad_inputs(tmp_path: Path) -> dict[str, Path]:
    text = tmp_path / "notes.rrd"
    text.write_text("these are not rerun data\n" * 20)
    empty = tmp_path / "empty.rrd"
    empty.write_bytes(b"")
    binary = tmp_path / "image.png"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 8)
    return {
        "missing": tmp_path / "nope.rrd",
        "directory": tmp_path,
        "text": text,
        "empty": empty,
        "binary": binary,
    }


@pytest.mark.parametrize("kind", ["missing", "directory", "text", "empty", "binary"])
def test_bad_input_exits_2_with_one_clear_line(tmp_path: Path, kind: str, capsys) -> None:
    path = bad_inputs(tmp_path)[kind]
    code = review_cli.run(parse(str(path)))
    out, err = capsys.readouterr()
    assert code == review.EXIT_BAD_INPUT == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("haptic-guide review: ")
    assert str(path) in lines[0]
    assert "Traceback" not in err


def test_messages_say_what_is_wrong(tmp_path: Path) -> None:
    paths = bad_inputs(tmp_path)
    for kind, words in {
        "missing": "no such file",
        "directory": "is a directory",
        "text": "not a readable rerun recording",
        "binary": "not a readable rerun recording",
    }.items():
        with pytest.raises(review.ReviewError, match=words):
            review.check_recording(paths[kind])


def test_a_recording_is_accepted(recording: Path) -> None:
    app_ids, has_tau = review.check_recording(recording)
    assert app_ids == ["haptic-guide"]
    assert has_tau  # SETTINGS is the five-bar: joint torques recorded


def test_the_review_layout_is_a_blueprint_for_the_recording(recording: Path, tmp_path) -> None:
    (rbl,) = review.write_blueprints(["haptic-guide"], True, tmp_path)
    stores = rr.chunk.RrdReader(rbl).blueprints()
    assert [s.application_id for s in stores] == ["haptic-guide"]


def test_web_review_serves_on_loopback_only(recording: Path) -> None:
    viewer, url, tmp = review.start_review(recording, web=True, quiet=True)
    try:
        assert url is not None and url.startswith("http://127.0.0.1:")
        split = urllib.parse.urlsplit(url)
        grpc = urllib.parse.parse_qs(split.query)["url"][0]
        assert grpc.startswith("rerun+http://127.0.0.1:")
        wait_for("127.0.0.1", split.port)
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200
        grpc_port = urllib.parse.urlsplit(grpc.replace("rerun+http", "http")).port
        wait_for("127.0.0.1", grpc_port)
        assert_loopback_only(split.port)
        assert_loopback_only(grpc_port)
    finally:
        viewer.stop()
        tmp.cleanup()
    assert not viewer.running()


def test_parser_defaults() -> None:
    args = parse("x.rrd")
    assert args.path == "x.rrd" and args.web is None and args.web_port == 0
    assert parse("x.rrd", "--web").web is True
    assert parse("x.rrd", "--native").web is False
    assert args.func is review_cli.run
