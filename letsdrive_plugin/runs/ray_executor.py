"""Batch jobs as Ray tasks: a local Ray started on demand, or an existing cluster.

The runner needs only :meth:`RayExecutor.imap_unordered`; rows still append to the run folder
on the machine that runs the command as each task finishes, so a killed run resumes there.  A
task whose worker dies (a SUMO crash, a lost node) is retried by Ray up to ``retries`` times;
an exception inside a drive comes back as the job's result, as with the local pool.
"""
from __future__ import annotations

from sumo_scenarios import UserError

from .executors import WorkerDied, _call


class RayExecutor:
    """``address``: None for a local Ray with ``workers`` CPUs, or an existing cluster ("auto",
    "ray://HOST:PORT")."""

    def __init__(self, address: str | None = None, workers: int = 1, retries: int = 2):
        try:
            import ray
        except ImportError:
            raise UserError("--executor ray needs Ray: pip install 'letsdrive[ray]'") from None
        self.ray, self.retries = ray, retries
        if not ray.is_initialized():
            options = {"include_dashboard": False, "log_to_driver": False}
            try:
                if address is None:
                    ray.init(num_cpus=workers, **options)
                else:
                    ray.init(address=address, **options)
            except (ConnectionError, ValueError, RuntimeError) as exc:
                raise UserError(f"cannot start or reach Ray at {address or 'a local instance'}: {exc}") from None

    def imap_unordered(self, fn, jobs):
        ray = self.ray
        task = ray.remote(num_cpus=1, max_retries=self.retries)(_call)
        pending = {task.remote(fn, job): job for job in jobs}
        try:
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    job = pending.pop(ref)
                    try:
                        result = ray.get(ref)
                    except ray.exceptions.RayTaskError as exc:  # the drive raised
                        result = exc.as_instanceof_cause()
                    except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError) as exc:
                        result = WorkerDied(f"Ray worker died on this job ({self.retries} retries): {exc}")
                    yield job, result
        except BaseException:  # Ctrl-C, or the caller closing us: do not wait for the drives
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
