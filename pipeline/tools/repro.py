"""Command `repro`: every stale stage of dvc.yaml, in dependency order, on every core (or a Ray cluster).

``dvc repro`` runs one stage after another, so on a machine with N cores N − 1 idle while the
train matrix and the evaluations run. This command computes the same thing with DVC as the
record: it reads the stage graph and the stale stages from DVC, and runs each stage's ``cmd``
(exactly dvc.yaml's) once every stage it depends on has finished, up to ``runner.workers`` at a
time (default: every core; each training process uses ``train.num_threads`` torch threads). A
stage goes through DVC's own steps: its non-persistent outputs are removed first, and once its
command has succeeded ``dvc commit`` records it in dvc.lock at once (its outputs go to the cache),
so a killed run keeps everything that finished. A stage downstream of one that ran is checked
again before it runs (DVC's rule: outputs that came back byte-identical leave it up to date).

A stage whose command fails (killed, out of memory) is run once more: training resumes from its
last checkpoint, so the retry ends where an uninterrupted run would. A stage that fails twice
stops only the stages that depend on it; everything else still runs, and the command ends with
an error naming both lists. Exit code 127 (the shell found no such command: the venv is not on
PATH) is not retried: it fails at once, saying so.

One `socialnav repro` at a time: the run holds ``.socialnav-repro/lock`` (its pid inside), and a second
one ends with one line naming that pid; so does a run that finds DVC's own lock held. Each stage
command runs in a process group of its own, which a small watcher process ends (SIGTERM, then
SIGKILL) when this command ends without ending them, even by SIGKILL: no stage outlives the run.

``runner.executor: ray`` sends the commands, one Ray task of one CPU each, to an existing Ray
cluster (``runner.ray_address``, else ``$RAY_ADDRESS``); the nodes must see this repository at
the same path (one machine, or a shared file system); dvc.lock is still written here. Ray is an
optional extra (``pip install -e '.[ray]'``) and, on these machines, runs inside a network
namespace (``make test-ray``). Nothing here listens on a network port: local workers are child
processes of this command.
"""

from __future__ import annotations

import fcntl
import os
import re
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field
from fnmatch import fnmatchcase
from pathlib import Path

from tqdm import tqdm

from socialnav.config import Params
from socialnav.errors import InputError
from socialnav.lockfile import LockFile

RETRIES = 1
LOG_DIR = ".socialnav-repro"   # one log per stage (git-ignored)
RUN_LOCK = "lock"              # <LOG_DIR>/lock: held (flock) by the running `socialnav repro`, its pid inside
TIMES = "times.tsv"            # <LOG_DIR>/times.tsv: one row per stage that finished (stage, seconds, finished at, UTC)
NOT_FOUND = 127                # the shell's exit code for a command it cannot find
STOP_GRACE_S = 10.0            # the watcher's wait between SIGTERM and SIGKILL of a stage's process group


@dataclass(frozen=True)
class Job:
    stage: str          # DVC's address of the stage, e.g. train@irl_risk-0
    cmd: str            # dvc.yaml's command for it


@dataclass
class Plan:
    """The stages to consider, in dependency order, with what each waits for and whether DVC calls it stale."""

    order: list[str]
    cmd: dict[str, str]
    upstream: dict[str, set[str]]
    stale: set[str]
    skipped_frozen: set[str] = field(default_factory=set)

    def downstream_of(self, stage: str) -> set[str]:
        """Every planned stage that depends on ``stage``, directly or not."""
        found: set[str] = set()
        frontier = {stage}
        while frontier:
            nxt = {s for s in self.order if self.upstream[s] & frontier} - found
            found |= nxt
            frontier = nxt
        return found


def plan(repo_dir: Path, targets: list[str] | None = None) -> Plan:
    """The stages of ``targets`` (DVC addresses or shell-style patterns such as ``train@*``; default every stage)
    and all they depend on, in an order where every stage comes after its dependencies."""
    import networkx as nx
    from dvc.repo import Repo

    with Repo(str(repo_dir)) as repo:
        graph = repo.index.graph               # edges run from a stage to the stages it depends on
        stages = {s.addressing: s for s in graph.nodes if s.cmd}
        if targets:
            chosen = {a for a in stages if any(fnmatchcase(a, t) or a.split("@")[0] == t for t in targets)}
            unknown = [t for t in targets if not any(fnmatchcase(a, t) or a.split("@")[0] == t for a in stages)]
            if unknown:
                raise InputError(f"repro: no stage of dvc.yaml matches {unknown}; stages: "
                                 f"{sorted({a.split('@')[0] for a in stages})}")
            for a in list(chosen):
                chosen |= {s.addressing for s in nx.descendants(graph, stages[a]) if s.cmd}
        else:
            chosen = set(stages)
        order = [s.addressing for s in reversed(list(nx.topological_sort(graph))) if s.addressing in chosen]
        upstream = {a: {u.addressing for u in graph.successors(stages[a]) if u.addressing in chosen} for a in order}
        frozen = {a for a in order if stages[a].frozen}
        # Each planned stage's own status, from the graph's stage objects (``repo.status(targets=...)`` resolves
        # the whole dvc.yaml again for each target it is given: ≈ 1 s a stage here, minutes for a plan).
        with repo.lock:
            stale = {a for a in order if a not in frozen and stages[a].status(check_updates=True)}
    return Plan(order=[a for a in order if a not in frozen], cmd={a: stages[a].cmd for a in order},
                upstream={a: upstream[a] - frozen for a in order if a not in frozen},
                stale=stale, skipped_frozen=frozen)


def _append_time(path: Path, stage: str, seconds: float) -> None:
    """One row of ``<LOG_DIR>/times.tsv``, appended as the stage is recorded (a killed run keeps what finished)."""
    new = not path.exists()
    with open(path, "a") as f:
        if new:
            f.write("stage\tseconds\tfinished_utc\n")
        f.write(f"{stage}\t{seconds:.1f}\t{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}\n")


def read_times(path: Path) -> dict[str, float]:
    """``{stage: seconds}`` from a ``times.tsv``: a stage that ran more than once keeps its last time; InputError
    naming the file and line for a row that is not ``stage<TAB>seconds<TAB>time``."""
    found: dict[str, float] = {}
    try:
        lines = Path(path).read_text().splitlines()
    except OSError as e:
        raise InputError(f"{path}: cannot read the stage times ({e.strerror}); `socialnav repro` writes them") from None
    for number, line in enumerate(lines[1:], start=2):
        parts = line.split("\t")
        try:
            found[parts[0]] = float(parts[1])
        except (IndexError, ValueError):
            raise InputError(f"{path}:{number}: expected 'stage<TAB>seconds<TAB>finished_utc', got {line!r}") from None
    return found


def times_table(times: dict[str, float]) -> str:
    """The stage times as a markdown table: one row per stage name (the part before '@'), then, for the stages of a
    matrix, one row per value of its first axis (a benchmark stage's fold, a train stage's method): stages, total
    and longest, s."""
    groups: dict[str, list[float]] = {}
    for address, seconds in times.items():
        name, _, item = address.partition("@")
        groups.setdefault(name, []).append(seconds)
        if item:
            groups.setdefault(f"{name}@{item.split('-')[0]}", []).append(seconds)
    rows = ["| stages | count | total s | longest s |", "|---|---|---|---|"]
    for key in sorted(groups, key=lambda k: (k.split("@")[0], "@" in k, k)):
        values = groups[key]
        label = f"`{key}`" if "@" not in key else f"&nbsp;&nbsp;`{key}`"
        rows.append(f"| {label} | {len(values)} | {sum(values):.0f} | {max(values):.0f} |")
    rows.append(f"| all | {len(times)} | {sum(times.values()):.0f} | {max(times.values(), default=0):.0f} |")
    return "\n".join(rows)


def _log(log_dir: Path, job: Job) -> Path:
    return log_dir / f"{job.stage.replace('@', '_')}.log"


_RUNNING: set[subprocess.Popen] = set()     # the stage commands running now (a SIGINT is passed on to them)
_RUNNING_LOCK = threading.Lock()
_WATCHER: list[subprocess.Popen] = []       # the watcher of this run's process groups (local executor only)

# The watcher: reads "+<pgid>" / "-<pgid>" lines (a stage's process group started / ended) from its stdin, which
# only this command holds; at the end of its input (this command ended, however) it ends every group still
# listed: SIGTERM, then SIGKILL after a grace. It ignores SIGINT and SIGHUP, which reach it with this command.
_WATCHER_CODE = r"""
import os, signal, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
signal.signal(signal.SIGHUP, signal.SIG_IGN)
groups = set()
for line in sys.stdin:
    if line[:1] in "+-" and line[1:].strip().isdigit():
        (groups.add if line[0] == "+" else groups.discard)(int(line[1:]))
def signal_all(sig):
    alive = False
    for g in groups:
        try:
            os.killpg(g, sig)
            alive = True
        except OSError:
            pass
    return alive
if signal_all(signal.SIGTERM):
    end = time.monotonic() + float(sys.argv[1])
    while signal_all(0) and time.monotonic() < end:
        time.sleep(0.05)
    signal_all(signal.SIGKILL)
"""


def _start_watcher() -> None:
    proc = subprocess.Popen([sys.executable, "-c", _WATCHER_CODE, str(STOP_GRACE_S)], stdin=subprocess.PIPE,
                            text=True, start_new_session=True)
    _WATCHER.append(proc)


def _tell_watcher(line: str) -> None:
    with _RUNNING_LOCK:
        for proc in _WATCHER:
            assert proc.stdin is not None   # Popen(stdin=PIPE)
            try:
                proc.stdin.write(line + "\n")
                proc.stdin.flush()
            except (OSError, ValueError):
                pass


def _stop_watcher() -> None:
    while _WATCHER:
        proc = _WATCHER.pop()
        assert proc.stdin is not None   # Popen(stdin=PIPE)
        try:
            proc.stdin.close()            # the end of its input: it ends what is left (nothing, normally)
        except OSError:
            pass
        try:
            proc.wait(timeout=STOP_GRACE_S + 5)
        except subprocess.TimeoutExpired:
            proc.kill()


def _run_job(job: Job, repo_dir: Path, threads: int, log_dir: Path) -> tuple[int, float]:
    """Run one stage's command in a process group of its own; returns its exit code and seconds. Output goes to
    ``<log_dir>/<stage>.log``."""
    # DVC_STAGE and DVC_ROOT as `dvc repro` sets them: a stage command reads its own key from DVC_STAGE.
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads),
           "DVC_STAGE": job.stage, "DVC_ROOT": str(repo_dir)}
    t0 = time.perf_counter()
    with open(_log(log_dir, job), "ab") as out:
        proc = subprocess.Popen(job.cmd, shell=True, cwd=repo_dir, env=env, stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)
        _tell_watcher(f"+{proc.pid}")
        with _RUNNING_LOCK:
            _RUNNING.add(proc)
        try:
            code = proc.wait()
        finally:
            with _RUNNING_LOCK:
                _RUNNING.discard(proc)
            _tell_watcher(f"-{proc.pid}")
    return code, time.perf_counter() - t0


def _interrupt_running() -> None:
    """Pass SIGINT on to the stage commands still running, each to its whole process group (they are not in this
    command's, so neither a terminal's Ctrl-C nor a `kill -INT` of this process reaches them): each stops as a
    SIGINT stops it (its own one line, in its log), so this process does not wait for them."""
    with _RUNNING_LOCK:
        for proc in _RUNNING:
            if proc.poll() is None:
                try:
                    os.killpg(proc.pid, signal.SIGINT)
                except OSError:
                    pass


class _Local:
    """Worker processes on this machine; threads of this process only wait on them."""

    def __init__(self, workers: int) -> None:
        self.pool = ThreadPoolExecutor(max_workers=workers)

    def submit(self, job: Job, repo_dir: Path, threads: int, log_dir: Path) -> Future:
        return self.pool.submit(_run_job, job, repo_dir, threads, log_dir)

    def wait(self, handles: list) -> list:
        return list(wait(handles, return_when=FIRST_COMPLETED)[0])

    def result(self, handle: Future) -> tuple[int, float]:
        return handle.result()

    def close(self) -> None:
        self.pool.shutdown()


class _Ray:
    """One Ray task (one CPU) per stage command, on an existing cluster."""

    def __init__(self, address: str | None) -> None:
        try:
            import ray
        except ImportError:
            raise InputError("runner.executor: ray needs the ray extra (pip install -e '.[ray]')") from None
        address = address or os.environ.get("RAY_ADDRESS")
        if not address:
            raise InputError("runner.executor: ray needs a cluster: set runner.ray_address or $RAY_ADDRESS")
        self.ray = ray
        ray.init(address=address, log_to_driver=False)
        self.task = ray.remote(num_cpus=1)(_run_job)

    def submit(self, job: Job, repo_dir: Path, threads: int, log_dir: Path):
        return self.task.remote(job, repo_dir, threads, log_dir)

    def wait(self, handles: list) -> list:
        return self.ray.wait(handles, num_returns=1)[0]

    def result(self, handle) -> tuple[int, float]:
        try:
            return self.ray.get(handle)
        except self.ray.exceptions.RayError:      # the task's worker died: a failed run, retried once
            return -1, 0.0

    def close(self) -> None:
        self.ray.shutdown()


class _Dvc:
    """DVC's side of running a stage by hand: remove its outputs first, commit it after, re-check staleness.

    The stages are resolved from dvc.yaml once: DVC resolves the whole file again for every stage named to it
    (``repo.status(targets=...)``, ``repo.commit(address)``: ≈ 1 s each for ~190 stages, minutes of the runner's
    core over a run). A stage object stays valid while others run: its status compares the workspace with its
    own dvc.lock entry, which only its own commit rewrites, and its commit is what ``repo.commit`` does, but for
    the write: dvc.lock is held in memory and written whole (:mod:`socialnav.lockfile`), not re-read by DVC
    at every stage (≈ 9 s a stage once the benchmark's lock nears its 0.7 MB, against ≈ 0.4 s).
    """

    def __init__(self, repo_dir: Path) -> None:
        from dvc.repo import Repo

        self.repo = Repo(str(repo_dir))
        self._stages = {s.addressing: s for s in self.repo.index.stages}
        self._locks: dict[str, LockFile] = {}

    def _stage(self, address: str):
        return self._stages[address]

    def is_stale(self, address: str) -> bool:
        with self.repo.lock:
            return bool(self._stage(address).status(check_updates=True))

    def prepare(self, address: str) -> None:
        """As ``dvc repro`` does before a command: remove the outputs that are not ``persist``."""
        with self.repo.lock:
            self._stage(address).remove_outs(ignore_remove=False, force=False)

    def commit(self, address: str) -> None:
        """Record the stage in dvc.lock and its outputs in the cache, as ``dvc repro`` (``repo.commit(address,
        force=True)``) does after a command."""
        from dvc.stage.serialize import to_lockfile

        stage = self._stage(address)
        path = stage.dvcfile._lockfile.path       # dvc.yaml's dvc.lock
        lock = self._locks.setdefault(path, LockFile(Path(path)))
        with self.repo.lock:
            stage.save()
            stage.commit()
            lock.put(to_lockfile(stage))

    def close(self) -> None:
        self.repo.close()


def _holder(path: Path) -> str:
    """The pid written in a lock file, as "pid N" (or "pid unknown")."""
    try:
        found = re.search(r"[0-9]+", path.read_text(errors="replace"))
    except OSError:
        found = None
    return f"pid {found.group(0)}" if found else "pid unknown"


def _hold_run_lock(log_dir: Path):
    """Hold ``<log_dir>/lock`` for this run (an open file with an flock, released when this process ends, however);
    InputError naming the holder when another `socialnav repro` has it."""
    log_dir.mkdir(exist_ok=True)
    path = log_dir / RUN_LOCK
    f = open(path, "a+")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.close()
        raise InputError(f"another `socialnav repro` holds dvc.lock ({_holder(path)}; {path}): wait for it to end "
                         "or stop it") from None
    f.seek(0)
    f.truncate()
    f.write(f"{os.getpid()}\n")
    f.flush()
    return f


def some(names: list[str], shown: int = 8) -> str:
    """``names`` for a one-line message: every one up to ``shown``, else the first ``shown`` and how many more (a
    failed training stage can block hundreds)."""
    if len(names) <= shown:
        return str(names)
    return f"{names[:shown]} and {len(names) - shown} more"


def clear_empty_rwlock(repo_dir: Path) -> bool:
    """Remove ``.dvc/tmp/rwlock`` when it is empty, and say so; True if it was. DVC killed while it rewrites that
    file (SIGTERM or SIGKILL at the start of `dvc repro`) leaves it empty, and every later DVC command then fails
    with a JSON traceback; an empty file holds no lock, and DVC writes a new one."""
    path = repo_dir / ".dvc" / "tmp" / "rwlock"
    try:
        if path.stat().st_size != 0:
            return False
        path.unlink()
    except FileNotFoundError:
        return False
    print(f"repro: removed an empty {path} (left by a DVC process that was killed; it held no lock)")
    return True


def run(params: Params, repo_dir: Path = Path("."), targets: list[str] | None = None, workers: int | None = None,
        dry: bool = False) -> dict[str, float]:
    """Run every stale stage of ``targets`` (default: the whole DAG); ``{stage: seconds}`` of those that ran."""
    from dvc.lock import LockError

    repo_dir = Path(repo_dir).resolve()
    lock = _hold_run_lock(repo_dir / LOG_DIR)
    try:
        clear_empty_rwlock(repo_dir)    # under this repository's run lock: no other `socialnav repro` is starting
        return _run(params, repo_dir, targets, workers, dry)
    except LockError:
        raise InputError(f"another DVC process holds the repository lock ({_holder(repo_dir / '.dvc/tmp/lock')}; "
                         f"{repo_dir / '.dvc/tmp/lock'}): wait for it to end") from None
    finally:
        lock.close()


def _run(params: Params, repo_dir: Path, targets: list[str] | None, workers: int | None,
         dry: bool) -> dict[str, float]:
    cfg = params.runner
    todo = plan(repo_dir, targets)
    n_workers = workers or cfg.workers or os.cpu_count() or 1
    where = f"{n_workers} worker(s)" if cfg.executor == "local" else "a Ray cluster"
    print(f"repro: {len(todo.stale)} of {len(todo.order)} stage(s) stale (more may follow from those that run); "
          f"{where}, {params.train.num_threads} torch thread(s) per training process")
    if dry:
        for address in todo.order:
            print(f"  {'stale' if address in todo.stale else 'up to date':>10}  {address}")
        return {}
    log_dir = repo_dir / LOG_DIR
    log_dir.mkdir(exist_ok=True)
    done: dict[str, float] = {}
    settled: set[str] = set()           # finished or found up to date
    ran: set[str] = set()
    failed: list[str] = []
    blocked: set[str] = set()
    tries = {a: 0 for a in todo.order}
    dvc = _Dvc(repo_dir)
    executor = None
    bar = tqdm(total=len(todo.order), desc="repro", unit="stage")
    running: dict = {}
    try:
        if cfg.executor == "local":
            _start_watcher()
        executor = _Local(n_workers) if cfg.executor == "local" else _Ray(cfg.ray_address)

        def start(address: str) -> None:
            job = Job(address, todo.cmd[address])
            running[executor.submit(job, repo_dir, params.train.num_threads, log_dir)] = job

        def schedule() -> None:
            """Start every stage whose dependencies are settled (or settle it when DVC finds it up to date)."""
            progress = True
            while progress:
                progress = False
                busy = {j.stage for j in running.values()}
                for address in todo.order:
                    if address in settled or address in blocked or address in busy or address in failed:
                        continue
                    if not todo.upstream[address] <= settled:
                        continue
                    # DVC's rule: a stage whose dependencies were just rebuilt is checked again (identical outputs
                    # leave it up to date); the others keep the status found at the start.
                    stale = dvc.is_stale(address) if todo.upstream[address] & ran else address in todo.stale
                    if stale:
                        if cfg.executor == "local" and len(running) >= n_workers:
                            return
                        dvc.prepare(address)
                        start(address)
                        busy.add(address)
                    else:
                        settled.add(address)
                        bar.update(1)
                        progress = True

        schedule()
        while running:
            for handle in executor.wait(list(running)):
                job = running.pop(handle)
                code, seconds = executor.result(handle)
                tries[job.stage] += 1
                if code == 0:
                    dvc.commit(job.stage)
                    done[job.stage] = seconds
                    settled.add(job.stage)
                    ran.add(job.stage)
                    bar.update(1)
                    tqdm.write(f"{job.stage}: done in {seconds:.0f} s, recorded in dvc.lock")
                    _append_time(log_dir / TIMES, job.stage, seconds)
                elif code == NOT_FOUND:          # no retry finds the command: the environment is wrong
                    failed.append(job.stage)
                    stopped = todo.downstream_of(job.stage) - settled
                    blocked |= stopped
                    bar.update(1 + len(stopped))
                    tqdm.write(f"{job.stage}: exit code 127, command not found: is the venv on PATH? (see "
                               f"{_log(log_dir, job)}); not retried; {len(stopped)} stage(s) that depend on it will "
                               "not run")
                elif tries[job.stage] <= RETRIES:
                    tqdm.write(f"{job.stage}: exit code {code}; retrying (training resumes from its last checkpoint)")
                    start(job.stage)
                else:
                    failed.append(job.stage)
                    stopped = todo.downstream_of(job.stage) - settled
                    blocked |= stopped
                    bar.update(1 + len(stopped))
                    tqdm.write(f"{job.stage}: failed twice (exit code {code}; see {_log(log_dir, job)}); "
                               f"{len(stopped)} stage(s) that depend on it will not run")
            schedule()
    except BaseException:
        _interrupt_running()     # interrupted (or failed): the running stages stop too
        raise
    finally:
        bar.close()
        if executor is not None:
            executor.close()
        _stop_watcher()
        dvc.close()
    if done:
        print(times_table(done))
    if failed:
        raise InputError(f"repro: {len(failed)} stage(s) failed: {some(failed)} (logs in {log_dir}); not run because "
                         f"they depend on them: {some(sorted(blocked))}; the {len(done)} finished one(s) are recorded "
                         "in dvc.lock")
    return done
