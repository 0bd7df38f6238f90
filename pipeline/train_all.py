"""Command `train-all`: every stale ``train@<method>-<seed>`` stage of dvc.yaml at once, on every core.

``dvc repro`` runs stages one after another, so the method × seed matrix would use one core.
This command asks DVC which ``train@…`` stages are stale, runs their commands (exactly the
``cmd`` dvc.yaml gives them) in parallel worker processes, one (method, seed) each
(``train.executor: local``; ``train.workers`` of them, default every core, one torch thread
each), and records every finished stage with ``dvc commit``, so DVC stays the record of what
ran: afterwards ``dvc repro`` finds those stages up to date and goes on with select, evaluate
and report. A worker that fails (killed, out of memory) is retried once; the trainer resumes
from that seed's last checkpoint, so the retry ends where an uninterrupted run would.
Nothing listens on a network port: the workers are child processes of this command.

``train.executor: ray`` sends the same commands, one Ray task each (one CPU), to an existing
Ray cluster (``train.ray_address``, else ``$RAY_ADDRESS``); the nodes must see this repository
at the same path (one machine, or a shared file system). Ray is an optional extra
(``pip install -e '.[ray]'``); on these machines it must run inside a network namespace
(``make test-ray`` shows how).

Run ``dvc repro features`` first (``make repro`` does: features, then this, then ``dvc repro``).
"""

from __future__ import annotations

import os
import subprocess
import time
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from socialnav.config import Params
from socialnav.errors import InputError

RETRIES = 1


@dataclass(frozen=True)
class Job:
    stage: str          # train@<method>-<seed>
    cmd: str            # dvc.yaml's command for it


def stale_jobs(repo_dir: Path) -> tuple[list[Job], int]:
    """The stale ``train@…`` stages (DVC's own status) and how many train stages dvc.yaml has."""
    from dvc.repo import Repo

    with Repo(str(repo_dir)) as repo:
        stages = repo.stage.collect("train")
        status = repo.status(targets=[s.addressing for s in stages])
    return [Job(s.addressing, s.cmd) for s in stages if s.addressing in status], len(stages)


def _log(log_dir: Path, job: Job) -> Path:
    return log_dir / f"{job.stage.replace('@', '_')}.log"


def _run_job(job: Job, repo_dir: Path, threads: int, log_dir: Path) -> tuple[int, float]:
    """Run one stage's command; returns its exit code and seconds. Output goes to ``<log_dir>/<stage>.log``."""
    env = {**os.environ, "OMP_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads)}
    t0 = time.perf_counter()
    with open(_log(log_dir, job), "ab") as out:
        code = subprocess.run(job.cmd, shell=True, cwd=repo_dir, env=env, stdout=out,
                              stderr=subprocess.STDOUT).returncode
    return code, time.perf_counter() - t0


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
            raise InputError("train.executor: ray needs the ray extra (pip install -e '.[ray]')") from None
        address = address or os.environ.get("RAY_ADDRESS")
        if not address:
            raise InputError("train.executor: ray needs a cluster: set train.ray_address or $RAY_ADDRESS")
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


def run(params: Params, repo_dir: Path = Path("."), workers: int | None = None) -> dict[str, float]:
    """Train every stale (method, seed) in parallel and commit each to dvc.lock; ``{stage: seconds}``."""
    cfg = params.train
    repo_dir = Path(repo_dir).resolve()
    n_workers = workers or cfg.workers or os.cpu_count() or 1
    jobs, total = stale_jobs(repo_dir)
    where = f"{min(n_workers, max(len(jobs), 1))} worker(s)" if cfg.executor == "local" else "a Ray cluster"
    print(f"train-all: {len(jobs)} of {total} train stage(s) stale; {where}, {cfg.num_threads} torch "
          "thread(s) each")
    if not jobs:
        return {}
    log_dir = repo_dir / ".train-all"
    log_dir.mkdir(exist_ok=True)
    done: dict[str, float] = {}
    failed: list[str] = []
    tries = {j.stage: 0 for j in jobs}
    executor = _Local(n_workers) if cfg.executor == "local" else _Ray(cfg.ray_address)
    bar = tqdm(total=len(jobs), desc="train-all", unit="run")
    try:
        running = {executor.submit(j, repo_dir, cfg.num_threads, log_dir): j for j in jobs}
        while running:
            for handle in executor.wait(list(running)):
                job = running.pop(handle)
                code, seconds = executor.result(handle)
                tries[job.stage] += 1
                if code == 0:
                    done[job.stage] = seconds
                    bar.update(1)
                    tqdm.write(f"{job.stage}: done in {seconds:.0f} s")
                elif tries[job.stage] <= RETRIES:
                    tqdm.write(f"{job.stage}: exit code {code}; retrying (it resumes from its last checkpoint)")
                    running[executor.submit(job, repo_dir, cfg.num_threads, log_dir)] = job
                else:
                    failed.append(job.stage)
                    bar.update(1)
                    tqdm.write(f"{job.stage}: failed twice (exit code {code}); see {_log(log_dir, job)}")
    finally:
        bar.close()
        executor.close()
    _commit(repo_dir, list(done))
    if failed:
        raise InputError(f"train-all: {len(failed)} stage(s) failed: {failed} (logs in {log_dir}); the "
                         f"{len(done)} finished one(s) are committed to dvc.lock")
    return done


def _commit(repo_dir: Path, stages: list[str]) -> None:
    """Record finished stages in dvc.lock (their outputs go to the DVC cache), as ``dvc repro`` would."""
    if not stages:
        return
    from dvc.repo import Repo

    with Repo(str(repo_dir)) as repo:
        for stage in stages:
            repo.commit(stage, force=True)
