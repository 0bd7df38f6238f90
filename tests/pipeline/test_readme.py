"""`socialnav readme`: every results block replaced and checked, markers refused in the summary, one error line
for a file that is not UTF-8."""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from pipeline.cli import app
from socialnav.report.summary import BEGIN, END

TABLE = "| method | success |\n|---|---|\n| orca | 0.650 |\n"


def _readme(tmp_path, text: str, table: str = TABLE):
    (tmp_path / "summary.md").write_text(table)
    (tmp_path / "R.md").write_text(text)
    return ["readme", "--summary", str(tmp_path / "summary.md"), "--readme", str(tmp_path / "R.md")]


def test_every_results_block_is_replaced_and_checked(tmp_path):
    block = f"{BEGIN}\n{TABLE}{END}"
    args = _readme(tmp_path, f"# x\n{block}\nmiddle\n{BEGIN}\nstale 0.999\n{END}\nend\n")
    res = CliRunner().invoke(app, [*args, "--check"])
    assert res.exit_code == 1 and "differ from" in res.output           # the first agrees, the second does not
    assert CliRunner().invoke(app, args).exit_code == 0
    assert (tmp_path / "R.md").read_text() == f"# x\n{block}\nmiddle\n{block}\nend\n"
    assert CliRunner().invoke(app, [*args, "--check"]).exit_code == 0


@pytest.mark.parametrize("table, message", [
    (f"{TABLE}{BEGIN}\n", "summary.md: holds the marker <!-- results:begin -->"),
    (f"{END}\n{TABLE}", "summary.md: holds the marker <!-- results:end -->"),
])
def test_markers_inside_the_summary_are_refused(tmp_path, table, message):
    args = _readme(tmp_path, f"{BEGIN}\nold\n{END}\n", table)
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2 and message in res.output, res.output
    assert (tmp_path / "R.md").read_text() == f"{BEGIN}\nold\n{END}\n"     # untouched


@pytest.mark.parametrize("text, message", [
    (f"{BEGIN}\n{BEGIN}\nx\n{END}\n{END}\n", "a results block inside another"),
    (f"{END}\n{BEGIN}\nx\n{END}\n", f"a marker {END} without its {BEGIN}"),
    (f"{BEGIN}\nx\n{END}\n{BEGIN}\nunclosed\n", f"a marker {END} without its {BEGIN}"),
])
def test_unpaired_or_nested_markers_are_refused(tmp_path, text, message):
    res = CliRunner().invoke(app, _readme(tmp_path, text))
    assert res.exit_code == 2 and message in res.output, res.output


@pytest.mark.parametrize("which", ["R.md", "summary.md"])
def test_a_file_that_is_not_utf8_is_one_error_line(tmp_path, which):
    args = _readme(tmp_path, f"{BEGIN}\nold\n{END}\n")
    (tmp_path / which).write_bytes(b"caf\xe9 \xff\xfe\n")
    res = CliRunner().invoke(app, args)
    expected = "the results table" if which == "summary.md" else "a README"
    assert res.exit_code == 2, res.output
    assert res.output.strip() == (f"error: {tmp_path / which}: not UTF-8 text (invalid continuation byte at byte 3); "
                                  f"expected {expected}"), res.output


def test_the_benchmark_block_is_its_own(tmp_path):
    from socialnav.report.benchmark import BEGIN as B_BEGIN
    from socialnav.report.benchmark import END as B_END

    results = f"{BEGIN}\nmain 0.661\n{END}"
    args = _readme(tmp_path, f"{results}\n{B_BEGIN}\nNot run yet\n{B_END}\n")
    assert CliRunner().invoke(app, [*args, "--benchmark"]).exit_code == 0
    assert (tmp_path / "R.md").read_text() == f"{results}\n{B_BEGIN}\n{TABLE}{B_END}\n"   # the main block untouched
    assert CliRunner().invoke(app, [*args, "--benchmark", "--check"]).exit_code == 0
    res = CliRunner().invoke(app, args[:2] + ["--readme", str(tmp_path / "nothing.md"), "--benchmark"])
    assert res.exit_code == 2
    only_main = _readme(tmp_path, f"{results}\n")
    res = CliRunner().invoke(app, [*only_main, "--benchmark"])
    assert res.exit_code == 2 and f"expected the markers {B_BEGIN} and {B_END}" in res.output


def test_the_main_block_brings_the_reports_picture_and_check_compares_it(tmp_path):
    table = "| method | zara success | zara collided |\n|---|---|---|\n| orca | 0.650 | 0.2 |\n"
    args = _readme(tmp_path, f"# x\n{BEGIN}\nold\n{END}\n", table)
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures/outcomes_zara.png").write_bytes(b"\x89PNG zara")
    (tmp_path / "figures/outcomes_other.png").write_bytes(b"\x89PNG other")
    assert CliRunner().invoke(app, args).exit_code == 0
    assert (tmp_path / "docs/outcomes.png").read_bytes() == b"\x89PNG zara"      # the table's first dataset's
    assert CliRunner().invoke(app, [*args, "--check"]).exit_code == 0
    (tmp_path / "figures/outcomes_zara.png").write_bytes(b"\x89PNG a newer run")
    res = CliRunner().invoke(app, [*args, "--check"])
    assert res.exit_code == 1 and "differ from" in res.output                      # a stale picture is a difference
    # The benchmark's block has no picture: nothing is copied.
    (tmp_path / "docs/outcomes.png").unlink()
    bench = ["readme", "--benchmark", "--summary", str(tmp_path / "summary.md"), "--readme", str(tmp_path / "R.md")]
    (tmp_path / "R.md").write_text("<!-- benchmark:begin -->\nold\n<!-- benchmark:end -->\n")
    assert CliRunner().invoke(app, bench).exit_code == 0 and not (tmp_path / "docs/outcomes.png").exists()
