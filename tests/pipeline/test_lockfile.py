"""The runner's dvc.lock writer: DVC reads back what was put, in DVC's order; a failed write keeps the old file."""

from __future__ import annotations

from collections import OrderedDict

import pytest
import yaml
from dvc.utils.serialize import load_yaml

from socialnav.lockfile import LockFile, dumps

# Strings that YAML 1.1 (the C emitter's resolver) and YAML 1.2 (DVC's reader) read differently, or that need
# quoting in both, and numbers whose text differs between the two dumpers.
TRICKY = {
    "strings": ["1e-06", "1e3", "1.5e3", "0o17", "0x1F", "012", "1_000", ".5", ".inf", "NaN", "on", "yes", "No",
                "null", "~", "", "2.0", "true", "a: b", "#x", "- x", "é", "line\nbreak"],
    "floats": [1e-06, 0.001, 1e300, 100.0, -0.0, float("inf")],
    "ints": [0, 17, -3, 2**40],
    "other": [True, False, None],
}


def _entry(name: str, md5: str) -> dict:
    return {name: {"cmd": f"socialnav {name} --out 'data/{name}'",
                   "deps": [{"path": "params.yaml", "hash": "md5", "md5": md5, "size": 12}],
                   "params": {"params.yaml": {"features.speed_eps": 1e-06, "train.seeds": [0, 1], "gamma": None}},
                   "outs": [{"path": f"data/{name}", "hash": "md5", "md5": md5 + ".dir", "size": 3, "nfiles": 1}]}}


def test_every_scalar_reads_back_the_same_with_dvcs_yaml_1_2_reader(tmp_path):
    text = dumps(TRICKY)
    path = tmp_path / "x.yaml"
    path.write_text(text)
    assert load_yaml(str(path)) == TRICKY
    assert yaml.safe_load(text) == TRICKY                       # and with YAML 1.1's
    # The strings only YAML 1.2 takes for numbers are quoted; without that, DVC would read 1e3 as 1000.0.
    assert "- '1e3'" in text and "- '0o17'" in text and "- '1.5e3'" in text
    assert "- 1.0e-06" in text                                  # a float stays a float in both
    plain = yaml.dump({"s": ["1e3", "0o17"]}, Dumper=yaml.SafeDumper)
    path.write_text(plain)
    assert load_yaml(str(path)) == {"s": [1000.0, 15]}          # the trap the dumper's resolvers close


def test_put_keeps_dvcs_order_and_what_dvc_wrote(tmp_path):
    path = tmp_path / "dvc.lock"
    lock = LockFile(path)
    lock.put(_entry("a", "1" * 32))
    lock.put(OrderedDict(b=OrderedDict(_entry("b", "2" * 32)["b"])))  # to_lockfile's type
    assert path.read_text().startswith("schema: '2.0'\nstages:\n  a:\n")    # a new file: the schema first
    lock.put(_entry("a", "3" * 32))                              # a stage run again keeps its place
    data = load_yaml(str(path))
    assert list(data) == ["schema", "stages"] and list(data["stages"]) == ["a", "b"]
    assert data["stages"]["a"] == _entry("a", "3" * 32)["a"] and data["stages"]["b"] == _entry("b", "2" * 32)["b"]
    assert data["stages"]["a"]["params"]["params.yaml"]["features.speed_eps"] == 1e-06
    # A lock that DVC wrote (ruamel's style: 1e-06 plain, a long value on its own line) is read as DVC reads it:
    # 1e-06 stays a float (a YAML 1.1 reader would make it the string '1e-06'), and its stages keep their order.
    dvc_text = ("schema: '2.0'\nstages:\n  z:\n    cmd: socialnav z\n    params:\n      params.yaml:\n"
                "        features.speed_eps: 1e-06\n    outs:\n    - path: \n        data/a/very/long/path\n"
                "      hash: md5\n      md5: " + "4a" * 16 + "\n")
    path.write_text(dvc_text)
    written = LockFile(path)
    written.put(_entry("a", "5" * 32))
    data = load_yaml(str(path))
    assert list(data["stages"]) == ["z", "a"]
    assert data["stages"]["z"] == {"cmd": "socialnav z", "params": {"params.yaml": {"features.speed_eps": 1e-06}},
                                   "outs": [{"path": "data/a/very/long/path", "hash": "md5", "md5": "4a" * 16}]}
    assert path.stat().st_mode & 0o777 == 0o644                # an artifact's mode (socialnav.io.atomic_path)


def test_a_write_that_fails_keeps_the_last_complete_file(tmp_path):
    path = tmp_path / "dvc.lock"
    lock = LockFile(path)
    lock.put(_entry("a", "1" * 32))
    before = path.read_bytes()
    with pytest.raises(yaml.representer.RepresenterError):
        lock.put({"b": {"cmd": object()}})                   # not representable: fails while dumping
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dvc.lock"]        # no temporary file left
    lock.put(_entry("c", "3" * 32))                              # and the failed entry is not kept in memory
    assert list(load_yaml(str(path))["stages"]) == ["a", "c"]
