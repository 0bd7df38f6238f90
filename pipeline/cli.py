"""The `socialnav` command: one sub-command per DVC stage, plus `repro`, `record`, `view`, `bench` and `ablate`.

Each command loads params.yaml, calls one stage function in `pipeline.<stage>` and
returns. Heavy imports happen inside the commands so `--help` stays instant.
Paths are arguments (dvc.yaml holds them); defaults match dvc.yaml for hand use.

No value of params.yaml is pasted into a dvc.yaml command: a foreach or matrix stage's command
spells its own key as a placeholder (``'{dataset}'``, ``'{method}'``, ...), which this CLI fills in
from ``$DVC_STAGE`` (the stage's address, set by ``dvc repro`` and ``socialnav repro``) after
checking it against the name rule (:func:`stage_arguments`). By hand, give the value itself.
"""

from __future__ import annotations

import os
import re
import signal
import sys
from pathlib import Path
from typing import NoReturn, Optional

import typer
from typer.core import TyperGroup

from socialnav import methods as registry
from socialnav import stages

INTERRUPTED = 130   # the shell's code for a command ended by SIGINT (128 + 2)


class Interrupted(BaseException):
    """SIGINT (Ctrl-C). Not a KeyboardInterrupt, which click turns into "Aborted!" and exit 1, and not an
    Exception, which code may catch: it unwinds every ``with`` and ``finally`` (the atomic writers remove their
    temporaries, a process pool waits for its workers) up to :class:`_App`, which prints one line."""


def _on_signal(signum: int, frame: object) -> None:
    raise Interrupted(signum)


class _App(typer.Typer):
    """The CLI: every command ends on SIGINT or SIGTERM with one ``error:`` line and exit code 130 or 143 (the shell's
    128 + the signal), no traceback; both leave what the other leaves (the atomic writers' temporaries removed).

    Worker processes a command starts ignore SIGINT (a terminal sends it to the whole process group):
    the command stops them itself.
    """

    def __call__(self, *args, **kwargs):
        previous = {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            return super().__call__(*args, **kwargs)
        except Interrupted as e:
            signum = e.args[0] if e.args else signal.SIGINT
            sys.stderr.write(f"error: interrupted ({signal.Signals(signum).name}); nothing half-written was kept "
                             "(run the command again to finish)\n")
            sys.exit(128 + signum)
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)


# The fields of each foreach / matrix stage's address (``<stage>@<key>``; a matrix joins its values with '-'),
# in dvc.yaml's order. A method name never holds a '-' (socialnav.methods), so `<method>-<dataset>` splits at
# the first one and `<method>-<seed>` at the last.
STAGE_FIELDS = stages.STAGE_FIELDS   # dvc.yaml's stage names and key fields: one table, socialnav/stages.py
_FIELD = re.compile(r"\{(dataset|feature_set|method|seed|crowd|fold)\}")
_STAGE_COMMANDS = {"dataset", "features", "train", "select", "evaluate", "record", "method-params"}


class StageAddressError(ValueError):
    """$DVC_STAGE is missing, of another stage, or holds a value outside the name rule."""


def stage_values(address: str) -> dict[str, str]:
    """``{field: value}`` of a foreach / matrix stage's DVC address, every value checked (StageAddressError).

    >>> stage_values("evaluate_learned@irl_risk-students001")
    {'method': 'irl_risk', 'dataset': 'students001'}
    """
    from socialnav.config import CROWDS, MAX_SEED, check_name
    from socialnav.errors import shown

    stage, at, key = address.partition("@")
    if not at or stage not in STAGE_FIELDS:
        raise StageAddressError(f"$DVC_STAGE {shown(address, 120)}: not a stage of dvc.yaml with a key "
                                f"(expected <stage>@<key>, stage one of {sorted(STAGE_FIELDS)})")
    fields = STAGE_FIELDS[stage]
    if fields[0] == "fold":   # <fold>[-<method>[-<seed>]]: no field holds a '-'
        parts = key.split("-")
        if len(parts) != len(fields):
            raise StageAddressError(f"$DVC_STAGE {shown(address, 120)}: expected {stage}@"
                                    + "-".join(f"<{f}>" for f in fields))
    elif len(fields) == 1:
        parts = [key]
    elif len(fields) == 3:   # <method>-<dataset>-<crowd>: neither a method nor a crowd holds a '-'
        method, dash, rest = key.partition("-")
        dataset, dash2, crowd = rest.rpartition("-")
        if not (dash and dash2):
            raise StageAddressError(f"$DVC_STAGE {shown(address, 120)}: expected "
                                    f"{stage}@<{fields[0]}>-<{fields[1]}>-<{fields[2]}>")
        parts = [method, dataset, crowd]
    else:
        head, dash, tail = key.rpartition("-") if fields[1] == "seed" else key.partition("-")
        if not dash:
            raise StageAddressError(f"$DVC_STAGE {shown(address, 120)}: expected {stage}@<{fields[0]}>-<{fields[1]}>")
        parts = [head, tail]
    values = dict(zip(fields, parts))
    for name, value in values.items():
        if name == "seed":
            if not re.fullmatch(r"[0-9]{1,10}", value) or int(value) > MAX_SEED:
                raise StageAddressError(f"$DVC_STAGE {shown(address, 120)}: seed {shown(value, 40)}: expected an "
                                        f"integer 0..{MAX_SEED}")
            continue
        try:
            check_name(value, name.replace("_", " "))
        except ValueError as e:
            raise StageAddressError(f"$DVC_STAGE {shown(address, 120)}: {e}") from None
        if name == "crowd" and value not in CROWDS:
            raise StageAddressError(f"$DVC_STAGE {shown(address, 120)}: crowd {shown(value, 40)}: expected one of "
                                    f"{list(CROWDS)}")
        if name in ("method", "fold") and "-" in value:
            raise StageAddressError(f"$DVC_STAGE {shown(address, 120)}: method {shown(value, 80)}: a method name "
                                    "holds no '-'")
    return values


def stage_arguments(args: list[str], environ=os.environ) -> list[str]:
    """``args`` with each placeholder ``{dataset}``, ``{feature_set}``, ``{method}``, ``{seed}`` replaced by the
    value in ``$DVC_STAGE`` (:func:`stage_values`); unchanged when there is none. StageAddressError when a
    placeholder has no checked value to take."""
    wanted = {m.group(1) for a in args for m in _FIELD.finditer(a)}
    if not wanted:
        return args
    address = environ.get("DVC_STAGE")
    shown_fields = ", ".join("{" + w + "}" for w in sorted(wanted))
    if not address:
        raise StageAddressError(f"{shown_fields} in the arguments is filled in from $DVC_STAGE, which `dvc repro` "
                                "and `socialnav repro` set; by hand, give the value itself")
    values = stage_values(address)
    missing = sorted(wanted - set(values))
    if missing:
        raise StageAddressError(f"$DVC_STAGE {address!r} has no {', '.join(missing)} for the arguments")
    return [_FIELD.sub(lambda m: values[m.group(1)], a) for a in args]


class _Group(TyperGroup):
    """The command group: a stage command's placeholders are filled in from $DVC_STAGE before it parses them."""

    def resolve_command(self, ctx, args):
        name, cmd, rest = super().resolve_command(ctx, args)
        if name in _STAGE_COMMANDS:
            try:
                rest = stage_arguments(rest)
            except StageAddressError as e:
                _fail(f"{name}: {e}")
        return name, cmd, rest


app = _App(
    cls=_Group,
    help="socialnav: learn socially compliant navigation from UCY pedestrian demonstrations "
    "(deterministic MEDIRL with risk-based features). Each command is one pipeline stage.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)

ParamsOpt = typer.Option(Path("params.yaml"), "--params", "-p", help="params.yaml to read", show_default=True)
FoldOpt = typer.Option(None, help="a benchmark fold (benchmark.folds): its training scenes, methods and seeds, and "
                       "its test scenes as the one evaluation dataset named after it (make benchmark)")


def _params(path: Path):
    """The validated params file; each warning of the validation as one ``warning: ...`` line (no Python
    warning header), a bad file as one ``error:`` line and exit 2."""
    import warnings

    from socialnav.config import ConfigError, load_params

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            loaded = load_params(path)
        except ConfigError as e:
            _fail(str(e))
    for w in {str(w.message): w for w in caught}.values():
        typer.secho(f"warning: {path}: {w.message}", fg=typer.colors.YELLOW, err=True)
    return loaded


def _fold_params(path: Path, fold: str | None):
    """The params file (:func:`_params`), as benchmark fold ``fold`` sees it when one is given."""
    loaded = _params(path)
    return loaded if fold is None else _run(loaded.fold, fold)


def _fail(message: str) -> NoReturn:
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(code=2)


def _run(fn, *args, **kwargs):
    """Call a stage; turn bad input and output that cannot be written into one ``error: <file>: ...`` line, exit 2.

    Input errors and the atomic writers' OutputError (a full or read-only disk) name their file;
    any other OSError (a folder that cannot be made, a missing permission) names its own file,
    else the stage's ``out``. Every other exception is a bug and keeps its traceback.
    """
    from socialnav.errors import InputError

    try:
        return fn(*args, **kwargs)
    except InputError as e:
        _fail(str(e))
    except OSError as e:
        from socialnav.io import describe_write_failure

        _fail(describe_write_failure(e, fallback=kwargs.get("out")))


@app.command()
def validate(
    out: Optional[Path] = typer.Option(None, help="marker file written when the params file validates "
                                       "(dvc.yaml: data/params.valid)"),
    params: Path = ParamsOpt,
) -> None:
    """Validate the whole params file (every section, key and value, every benchmark fold, the float path); exit 2
    naming the bad key."""
    from pipeline import validate as stage
    from socialnav import floatpath
    from socialnav.errors import InputError

    loaded = _params(params)
    _run(floatpath.mode)
    try:
        loaded.check_benchmark()
    except InputError as e:
        _fail(f"{params}: {e} (dvc.yaml holds every fold's stages beside the main run's, so they are checked too)")
    if out is not None:
        _run(stage.run, loaded, out=out)
    typer.echo(f"{params}: valid")


@app.command()
def fetch(
    out: Path = typer.Option(Path("data/raw"), help="folder that receives the raw file of every registered scene"),
    mirror: Optional[Path] = typer.Option(None, help="local folder with the raw files "
                                          "(default: $SOCIALNAV_DATA_MIRROR, then data.mirror)"),
    params: Path = ParamsOpt,
) -> None:
    """Get every registered scene's raw file (data/raw, its file or the mirror, then its URL), sha256-checked."""
    from pipeline import fetch as stage

    _run(stage.run, _params(params), out=out, mirror=mirror)


@app.command()
def parse(
    raw: Path = typer.Option(Path("data/raw"), help="folder with the fetched raw files"),
    out: Path = typer.Option(Path("data/scenes"), help="folder for <scene>.parquet and <scene>.json"),
    scene: Optional[list[str]] = typer.Option(None, help="parse only these registered scenes (default: all of "
                                              "data.scenes)"),
    params: Path = ParamsOpt,
) -> None:
    """Turn every registered raw file (vsp, social_gan, obsmat) into a scene at data.fps in metres."""
    from pipeline import parse as stage

    _run(stage.run, _params(params), raw=raw, out=out, only=scene)


@app.command()
def scenes(
    scenes_dir: Path = typer.Option(Path("data/scenes"), "--scenes", help="folder with parsed scenes"),
    params: Path = ParamsOpt,
) -> None:
    """List the registered scenes (data.scenes): format, source, pin, pedestrians, lengths, annotation rate."""
    from pipeline import scenes as stage

    _run(stage.run, _params(params), scenes=scenes_dir)


@app.command()
def dataset(
    name: str = typer.Option(..., help="evaluation dataset (eval.datasets key)"),
    scenes: Path = typer.Option(Path("data/scenes"), help="folder with parsed scenes"),
    out: Path = typer.Option(..., help="folder that receives the dataset's scenes"),
    fold: Optional[str] = FoldOpt,
    params: Path = ParamsOpt,
) -> None:
    """Copy the scenes of one evaluation dataset into their own folder (what `evaluate` reads)."""
    from pipeline import dataset as stage

    _run(stage.run, _fold_params(params, fold), name=name, scenes=scenes, out=out)


@app.command()
def features(
    feature_set: str = typer.Option(..., "--feature-set", "-f", help="feature set name (risk, risk_ext, sam_gc, "
                                    "vasquez_f1_gc, vasquez_f3_gc)"),
    scenes: Path = typer.Option(Path("data/scenes"), help="folder with parsed scenes"),
    out: Path = typer.Option(Path("data/features"), help="output folder (receives <scene>.npz)"),
    params: Path = ParamsOpt,
) -> None:
    """Precompute the expert feature trajectories and expert SVF of every features.scenes scene."""
    from pipeline import features as stage

    _run(stage.run, _params(params), feature_set=feature_set, scenes=scenes, out=out)


@app.command()
def train(
    method: str = typer.Option(..., help="learned method: " + ", ".join(registry.LEARNED)),
    seed: int = typer.Option(..., min=0, max=2**32 - 1, help="random seed"),
    scenes: Path = typer.Option(Path("data/scenes"), help="folder with parsed scenes"),
    features_dir: Path = typer.Option(Path("data/features"), "--features", help="folder with precomputed features"),
    out: Path = typer.Option(..., help="run folder (checkpoints + history.tsv + run.json)"),
    timings: Optional[Path] = typer.Option(None, help="JSON file that collects the wall time of every iteration "
                                           "(dvc.yaml: data/timings/train/<method>/seed_<k>.json)"),
    method_params: Optional[Path] = typer.Option(None, help="the method_params stage's <method>.json, checked "
                                                 "against the params file (dvc.yaml: "
                                                 "data/method_params/<method>.json)"),
    fold: Optional[str] = FoldOpt,
    params: Path = ParamsOpt,
) -> None:
    """Train one learned method and seed (MEDIRL, the RL baseline, BC, GAIL or AIRL); resumable."""
    from pipeline import train as stage

    _run(stage.run, _fold_params(params, fold), method=method, seed=seed, scenes=scenes, features=features_dir, out=out,
         timings=timings, method_params=method_params)


@app.command("method-params")
def method_params(
    out: Path = typer.Option(Path("data/method_params"), help="folder that receives <method>.json per train.methods "
                             "method"),
    fold: Optional[str] = FoldOpt,
    params: Path = ParamsOpt,
) -> None:
    """Write, per learned method, the params its runs read (what each train stage of dvc.yaml depends on)."""
    from pipeline import method_params as stage

    methods = _run(stage.run, _fold_params(params, fold), out=out)
    typer.echo(f"{out}: {len(methods)} methods")


@app.command("benchmark-report")
def benchmark_report(
    eval_dir: Path = typer.Option(Path("data/benchmark_eval"), "--eval", help="folder of <fold>/<method>/ evaluations"),
    out: Path = typer.Option(Path("reports"), help="folder for benchmark.md, benchmark_summary.md, benchmark.json"),
    params: Path = ParamsOpt,
) -> None:
    """The leave-one-out benchmark's tables: methods x folds and the mean, paired tests, collision floors."""
    from pipeline import benchmark_report as stage
    from pipeline.report import git_commit

    _run(stage.run, _params(params), eval_dir=eval_dir, out=out, git_commit=git_commit())


@app.command()
def repro(
    targets: Optional[list[str]] = typer.Argument(None, help="stages to bring up to date, with what they depend on: "
                                                  "names (train, evaluate_learned), addresses (train@irl_risk-0) or "
                                                  "patterns ('train@*'); default: every stage"),
    workers: Optional[int] = typer.Option(None, min=1, help="worker processes (default: runner.workers, else every "
                                          "core)"),
    dry: bool = typer.Option(False, "--dry", help="only list the stages and whether DVC finds them stale"),
    times: bool = typer.Option(False, "--times", help="only print the stage times that every run recorded in "
                               ".socialnav-repro/times.tsv, by stage and by the first matrix axis (a fold, a method)"),
    params: Path = ParamsOpt,
) -> None:
    """Run the stale stages of dvc.yaml in dependency order on every core, each recorded in dvc.lock as it ends."""
    from pipeline.tools import repro as stage

    if times:
        if targets:
            raise typer.BadParameter("--times prints what earlier runs recorded: give no stages")
        print(stage.times_table(stage.read_times(Path(stage.LOG_DIR) / stage.TIMES)))
        return
    _run(stage.run, _params(params), repo_dir=Path("."), targets=targets or None, workers=workers, dry=dry)


@app.command()
def select(
    method: str = typer.Option(..., help="learned method"),
    runs: Optional[Path] = typer.Option(None, help="folder of the method's seed_<k>/ run folders "
                                        "(default: data/models/<method>/seeds)"),
    out: Optional[Path] = typer.Option(None, help="selected.json to write "
                                       "(default: data/models/<method>/selected.json)"),
    fold: Optional[str] = FoldOpt,
    params: Path = ParamsOpt,
) -> None:
    """Pick, for each seed of train.seeds, the iteration to evaluate (train.select_by)."""
    from pipeline import select as stage
    from socialnav.artifacts import MethodModels

    trained = MethodModels(Path("data/models"), method)
    _run(stage.run, _fold_params(params, fold), method=method, runs=runs or trained.runs, out=out or trained.selection)


@app.command("reward-probe")
def reward_probe(
    models: Path = typer.Option(Path("data/models"), help="folder with <method>/selected.json and <method>/seeds/"),
    scenes: Path = typer.Option(Path("data/scenes"), help="folder with parsed scenes"),
    out: Path = typer.Option(Path("data/reward_probe.json"), help="JSON to write"),
    params: Path = ParamsOpt,
) -> None:
    """Every learned reward on the demonstrations of eval.datasets, by time to contact and φ_R risk."""
    from pipeline import reward_probe as stage

    _run(stage.run, _params(params), models=models, scenes=scenes, out=out)


@app.command()
def evaluate(
    method: str = typer.Option(..., help="method (learned or baseline)"),
    dataset: str = typer.Option(..., help="evaluation dataset (eval.datasets key)"),
    scenes: Path = typer.Option(Path("data/scenes"), help="folder with parsed scenes"),
    selection: Optional[Path] = typer.Option(None, help="learned methods: selected.json of the method"),
    runs: Optional[Path] = typer.Option(None, help="learned methods: folder of the method's seed_<k>/ run folders"),
    out: Path = typer.Option(..., help="output folder (episodes.parquet, metrics.json)"),
    recordings: Optional[Path] = typer.Option(None, help="folder for .rrd recordings (omit: none)"),
    crowd: Optional[str] = typer.Option(None, help="a comparison against this crowd (replay | reactive) instead of "
                                        "eval.crowd: outcomes only, no drift, ADE/FDE or recordings "
                                        "(dvc.yaml: compare_learned, compare_baseline)"),
    fold: Optional[str] = FoldOpt,
    params: Path = ParamsOpt,
) -> None:
    """Evaluate one method on one dataset: episodes.parquet, metrics.json and Rerun recordings."""
    from pipeline import evaluate as stage

    _run(stage.run, _fold_params(params, fold), method=method, dataset=dataset, scenes=scenes, selection=selection,
         runs=runs, out=out, recordings=recordings, crowd=crowd)


@app.command()
def record(
    dataset: str = typer.Option(..., help="evaluation dataset (eval.datasets key)"),
    scene_layer: bool = typer.Option(False, "--scene-layer", help="write the scene layer (the replayed crowd, "
                                     "once per scene) of every scene of the dataset instead of one episode"),
    method: Optional[str] = typer.Option(None, help="method (learned or baseline) of the episode"),
    ped: Optional[int] = typer.Option(None, help="pedestrian id the agent replaces"),
    seed: int = typer.Option(0, help="seed of the learned model"),
    scene: Optional[str] = typer.Option(None, help="scene inside the dataset (default: the first with that id)"),
    scenes: Path = typer.Option(Path("data/scenes"), help="folder with parsed scenes"),
    models: Path = typer.Option(Path("data/models"), help="folder with <method>/seeds/ and <method>/selected.json"),
    out: Optional[Path] = typer.Option(None, help="output folder (default: data/recordings/adhoc; with "
                                       "--scene-layer data/recordings/scenes/<dataset>)"),
    params: Path = ParamsOpt,
) -> None:
    """Write one Rerun recording (.rrd) of one evaluated episode on demand, or a dataset's scene layers."""
    from pipeline import record as stage

    if scene_layer:
        _run(stage.scene_layers, _params(params), dataset=dataset, scenes=scenes,
             out=out or Path("data/recordings/scenes") / dataset)
        return
    if method is None or ped is None:
        _fail("give --method and --ped (one episode), or --scene-layer")
    _run(stage.run, _params(params), method=method, dataset=dataset, ped=ped, seed=seed, scene=scene,
         scenes=scenes, models=models, out=out or Path("data/recordings/adhoc"))


@app.command()
def view(
    dataset: str = typer.Option(..., help="evaluation dataset (eval.datasets key)"),
    ped: int = typer.Option(..., help="pedestrian id the agents replaced"),
    method: Optional[list[str]] = typer.Option(None, help="method to show (repeatable; default: every evaluated "
                                               "method with a recording of this pedestrian)"),
    seed: Optional[int] = typer.Option(None, help="seed of the learned methods (default: every seed; baselines "
                                       "have seed 0 only)"),
    scene: Optional[str] = typer.Option(None, help="scene inside the dataset, when the id is in several"),
    recordings: Path = typer.Option(Path("data/recordings"), help="folder with <method>/<dataset>/index.parquet "
                                    "and scenes/<dataset>/<scene>.rrd"),
    print_only: bool = typer.Option(False, "--print", help="only print the viewer command"),
    screenshot: Optional[Path] = typer.Option(None, help="save a headless screenshot (PNG) instead of opening "
                                              "a window (needs a Vulkan driver, e.g. Debian mesa-vulkan-drivers)"),
    frame: Optional[int] = typer.Option(None, help="scene frame of the screenshot (default: mid-episode)"),
    params: Path = ParamsOpt,
) -> None:
    """Open one pedestrian's episodes (several methods overlaid, in the scene's crowd) in the Rerun viewer."""
    from pipeline.tools import view as stage

    code = _run(stage.run, _params(params), dataset=dataset, ped=ped, methods=method or None, seed=seed,
                scene=scene, recordings=recordings, print_only=print_only, screenshot=screenshot, frame=frame)
    if code:
        raise typer.Exit(code=code)


@app.command()
def report(
    eval_dir: Path = typer.Option(Path("data/eval"), "--eval", help="folder with <method>/<dataset>/ results"),
    models: Path = typer.Option(Path("data/models"), help="folder with trained models"),
    recordings: Path = typer.Option(Path("data/recordings"), help="folder with recordings"),
    scenes: Path = typer.Option(Path("data/scenes"), help="folder with parsed scenes (for setup facts)"),
    reward_probe: Optional[Path] = typer.Option(None, help="reward_probe.json of `socialnav reward-probe` (omit: "
                                                "no table of the learned rewards on the demonstrations)"),
    out: Path = typer.Option(Path("reports"), help="output folder"),
    params: Path = ParamsOpt,
) -> None:
    """Write reports/: report.md, PNG figures, metrics.json and plot data."""
    from pipeline import report as stage

    _run(stage.run, _params(params), eval_dir=eval_dir, models=models, recordings=recordings,
         scenes=scenes, out=out, params_path=params, reward_probe=reward_probe)


@app.command()
def replicate(
    replica: Optional[list[str]] = typer.Option(None, "--replica", help="seeds (new seeds) and/or native (the native "
                                                "float path); default: both"),
    seeds: Optional[str] = typer.Option(None, help="the seed replica's seeds, comma-separated (default: as many as "
                                        "benchmark.seeds, after its largest)"),
    report_only: bool = typer.Option(False, "--report-only", help="run nothing: only the report from the replicas' "
                                     "benchmark.json"),
    out: Path = typer.Option(Path("reports"), help="folder for replication.md and replication.json"),
    params: Path = ParamsOpt,
) -> None:
    """Rerun the benchmark on new seeds and on the native float path; check the first run's prediction intervals."""
    from pipeline.tools import replicate as stage

    chosen = None
    if seeds is not None:
        try:
            chosen = [int(s) for s in seeds.split(",") if s.strip()]
        except ValueError:
            _fail(f"--seeds {seeds!r}: expected comma-separated integers, e.g. 5,6,7,8,9")
    _run(stage.run, _params(params), repo=Path("."), replicas=replica or None, seeds=chosen, out=out,
         report_only=report_only)


@app.command()
def profile(
    path: Path = typer.Argument(..., help="a params profile, e.g. profiles/paper.yaml"),
    params: Path = ParamsOpt,
) -> None:
    """Write a profile's values into params.yaml (comments kept, validated); `make repro PROFILE=...` runs it."""
    from pipeline.tools import profile as stage

    _run(stage.run, profile=path, params_path=params)


@app.command()
def readme(
    summary: Optional[Path] = typer.Option(None, help="the results table written by `socialnav report` (default: "
                                           "reports/summary.md; with --benchmark reports/benchmark_summary.md)"),
    benchmark: bool = typer.Option(False, "--benchmark", help="the benchmark's block (make benchmark) instead of the "
                                   "main run's"),
    readme_path: Path = typer.Option(Path("README.md"), "--readme", help="the README whose results block is replaced"),
    check: bool = typer.Option(False, "--check", help="change nothing: exit 1 if README's results differ from the "
                               "summary"),
) -> None:
    """Copy the report's results table into README (between its results markers); `make repro` runs it."""
    from pipeline.tools import readme as stage

    default = Path("reports/benchmark_summary.md" if benchmark else "reports/summary.md")
    code = _run(stage.run, summary=summary or default, readme=readme_path, check=check, benchmark=benchmark)
    if code:
        raise typer.Exit(code=code)


@app.command("dvc-deps")
def dvc_deps(
    dvc_yaml: Path = typer.Option(Path("dvc.yaml"), "--dvc-yaml", help="the dvc.yaml whose stages' code deps are "
                                  "rewritten"),
    check: bool = typer.Option(False, "--check", help="change nothing: exit 1 if a stage's code deps are not its "
                               "imports"),
) -> None:
    """Write every stage's code deps into dvc.yaml from the imports of its command (after a module moves)."""
    from pipeline.tools import dvc_deps as stage

    code = _run(stage.run, dvc_yaml=dvc_yaml, check=check)
    if code:
        raise typer.Exit(code=code)


@app.command()
def bench(
    scenes: Path = typer.Option(Path("data/scenes"), help="folder with parsed scenes (parsed from the mirror "
                                "if missing)"),
    scene: str = typer.Option("students003", help="scene to benchmark on"),
    steps: int = typer.Option(200, help="lock-step steps per measurement"),
    what: Optional[list[str]] = typer.Option(
        None, help="only these groups: env, svf, a2c, irl, eval, record, gym, pool, lock, fold"),
    json_out: Optional[Path] = typer.Option(None, "--json", help="also write the figures to this JSON file "
                                            "(stable keys: pipeline/tools/bench.py)"),
    against: Optional[Path] = typer.Option(None, help="an earlier --json file: print each figure's ratio to it"),
    params: Path = ParamsOpt,
) -> None:
    """Throughput of the hot paths: decisions/s, A2C and PPO updates, SVF pass, IRL iteration (also at a fold's scale),
    evaluation, recording."""
    from pipeline.tools import bench as stage

    _run(stage.run, _params(params), scenes=scenes, scene=scene, steps=steps, what=what, json_out=json_out,
         against=against)


@app.command()
def ablate(
    variants: Optional[Path] = typer.Option(None, help="YAML file: variant name -> list of 'section.key=value' "
                                            "overrides (default: one variant, 'base', from --set)"),
    set_: Optional[list[str]] = typer.Option(None, "--set", "-S", help="override of the 'base' variant, "
                                             "section.key=value (repeatable)"),
    only: Optional[list[str]] = typer.Option(None, help="run (or table) only these variants of --variants "
                                             "(repeatable)"),
    method: list[str] = typer.Option(["irl_risk", "rl_risk"], help="learned methods (repeatable)"),
    seed: list[int] = typer.Option([0, 1, 2], help="seeds (repeatable)"),
    dataset: list[str] = typer.Option(["students001", "zara"], help="evaluation datasets (repeatable)"),
    scenes: Path = typer.Option(Path("data/scenes"), help="folder with parsed scenes"),
    work: Path = typer.Option(Path("data/ablations"), help="folder for the runs' checkpoints"),
    out: Path = typer.Option(Path("data/ablations/ablations.tsv"), help="TSV that receives one row per run and "
                             "dataset (appended)"),
    workers: int = typer.Option(2, min=1, help="worker processes (one torch thread each)"),
    max_eval_peds: Optional[int] = typer.Option(None, help="evaluate only the first N pedestrians per scene"),
    table: bool = typer.Option(False, "--table", help="run nothing: print --out as a markdown table (mean ± sd "
                               "over seeds), variants in the order of --variants"),
    plot: Optional[Path] = typer.Option(None, help="run nothing: draw --out's success on --dataset against training "
                                        "time per method, one point per variant (PNG)"),
    params: Path = ParamsOpt,
) -> None:
    """Train + evaluate params variants x methods x seeds (not a stage): the numbers of docs/ablations.md."""
    from pipeline.tools import ablate as stage
    from socialnav.config import ConfigError, read_yaml

    if variants is not None:
        try:
            spec = read_yaml(variants)
        except ConfigError as e:
            _fail(str(e))
        if not isinstance(spec, dict) or not all(isinstance(v, list) for v in spec.values()):
            _fail(f"{variants}: expected a mapping variant -> list of 'section.key=value' overrides")
        spec = {str(k): [str(x) for x in v] for k, v in spec.items()}
        from socialnav.config import check_name

        for name in spec:       # a variant name is a word of the table: no tab or newline can make up rows
            try:
                check_name(name, "variant")
            except ValueError as e:
                _fail(f"{variants}: {e}")
        unknown = sorted(set(only or []) - set(spec))
        if unknown:
            _fail(f"--only {unknown}: not variants of {variants} (it has {list(spec)})")
        spec = {k: v for k, v in spec.items() if not only or k in only}
    else:
        spec = {"base": list(set_ or [])}
    if table or plot is not None:
        rows = _run(stage.read_table, out)
        order = [v for v in spec if v in set(rows["variant"])] if variants else None
        if plot is not None:
            _run(stage.budget_figure, rows, order, dataset[0], plot)
            typer.echo(f"{plot}: success on {dataset[0]} against training time")
        if table:
            typer.echo(stage.markdown(rows, order))
        return
    result = _run(stage.run, params, spec, method, seed, scenes, work, out, dataset, workers, max_eval_peds)
    typer.echo(stage.summary(result).to_string(float_format=lambda x: f"{x:.3f}"))


def main() -> None:  # pragma: no cover
    sys.exit(app())


if __name__ == "__main__":  # pragma: no cover - `python -m pipeline.cli` (socialnav bench runs stages so)
    main()
