"""The bad-input corpus (tests/badinput/cases.yaml): every file is refused in-process with exit
code 2, a message naming what to fix, no traceback, and nothing written."""
from pathlib import Path

import pytest
import yaml

from afcjax import ilc, sweep, tune

HERE = Path(__file__).parent / "badinput"
CASES = yaml.safe_load((HERE / "cases.yaml").read_text())
MAIN = {"sweep": sweep.main, "tune": tune.main, "ilc": ilc.main}


def test_corpus_is_complete():
    """Every file in the folder has a case, and the corpus keeps at least 40 files."""
    on_disk = {p.name for p in HERE.iterdir() if p.name != "cases.yaml"}
    assert on_disk <= set(CASES), sorted(on_disk - set(CASES))
    assert len(on_disk) >= 40


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_file_is_refused(name, tmp_path, capsys):
    case = CASES[name]
    out_file = tmp_path / "existing.txt"
    out_file.write_text("keep me\n")
    args = [a.replace("OUT_FILE", str(out_file)) for a in case.get("args", [])]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "out")]
    before = sorted(p.name for p in HERE.iterdir())
    rc = MAIN[case.get("cmd", "sweep")]([str(HERE / name), *args, "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err
    assert err.startswith("error: ") and str(HERE / name) in err or "--out" in args[:1]
    for needle in case["expect"]:
        assert needle.lower() in err.lower(), f"{needle!r} not in {err!r}"
    assert not (tmp_path / "out").exists()
    assert out_file.read_text() == "keep me\n"
    assert sorted(p.name for p in HERE.iterdir()) == before


def test_yaml_numbers_follow_the_core_schema(tmp_path):
    """YAML 1.2 core schema, not PyYAML's 1.1: 010 is ten, 0o/0x are octal/hex, base 60 and _ are strings."""
    from afcjax.files import io

    f = tmp_path / "n.yaml"
    f.write_text("a: 010\nb: 0o17\nc: 0x1F\nd: 1:40\ne: 1_000\nf: 0b11\ng: 1e-6\nh: -.inf\ni: on\nj: 12:30:00\n")
    d = io.Doc(f).data
    assert d == {"a": 10, "b": 15, "c": 31, "d": "1:40", "e": "1_000", "f": "0b11", "g": 1e-6, "h": -float("inf"),
                 "i": "on", "j": "12:30:00"}
    assert type(d["a"]) is int and type(d["g"]) is float
