"""The Typer CLI: every command documents every option; bad params exit 2 with the key."""

from __future__ import annotations

import re

import pytest
import yaml
from typer.testing import CliRunner

from pipeline.cli import app

runner = CliRunner()
COMMANDS = ["fetch", "parse", "features", "train", "select", "evaluate", "record", "report", "bench", "reward-probe"]


def test_top_level_help_lists_every_command():
    out = runner.invoke(app, ["--help"], terminal_width=200).output
    for c in COMMANDS:
        assert re.search(rf"\b{c}\b", out), c


@pytest.mark.parametrize("command", COMMANDS)
def test_every_option_has_help(command):
    result = runner.invoke(app, [command, "--help"], terminal_width=200, env={"NO_COLOR": "1"})
    assert result.exit_code == 0
    cmd = next(c for c in app.registered_commands if (c.name or c.callback.__name__) == command)
    import inspect

    for name, param in inspect.signature(cmd.callback).parameters.items():
        info = param.default
        assert getattr(info, "help", None), f"{command} --{name} has no help text"
        flag = "--" + name.replace("_", "-")
        decls = getattr(info, "param_decls", None) or ()
        assert any(d in result.output for d in (flag, *decls)), f"{command}: {flag} missing from --help"


def test_misspelt_param_exits_2_naming_the_key(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text(yaml.safe_dump({"featurs": {}}))
    result = runner.invoke(app, ["features", "-f", "risk", "--params", str(p)])
    assert result.exit_code == 2 and "featurs: unknown key" in result.output


def test_unknown_feature_set_exits_2(tmp_path):
    result = runner.invoke(app, ["features", "-f", "nope", "--scenes", str(tmp_path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "unknown feature set 'nope'" in result.output
    assert not (tmp_path / "o").exists()


def test_a_file_registered_twice_is_one_warning_line(tmp_path):
    from socialnav.config import default_registry

    scenes = {n: s.model_dump() for n, s in default_registry().items()}
    scenes["copy001"] = scenes["students001"]
    p = tmp_path / "params.yaml"
    p.write_text(yaml.safe_dump({"data": {"scenes": scenes}}, sort_keys=False))
    result = runner.invoke(app, ["validate", "--params", str(p)])
    assert result.exit_code == 0, result.output
    warning = [ln for ln in result.output.splitlines() if "register the same file" in ln]
    assert warning == [f"warning: {p}: data.scenes: 'copy001' and 'students001' register the same file ({key})"
                       for key in (scenes["students001"]["sha256"], "students001.vsp")], result.output
    assert "UserWarning" not in result.output and "pydantic" not in result.output
