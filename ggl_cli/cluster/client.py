"""The client's side of a cluster run: connecting, sending files, submitting tasks.

* ``--scheduler tcp://HOST:PORT`` (or ``HOST:PORT``, ``tls://...``): a running ``dask
  scheduler``. The address is first probed with a plain TCP connection (a refused
  connection or an unknown host fails at once, a silent one after :data:`PROBE_TIMEOUT`),
  then Dask's handshake gets :data:`CONNECT_TIMEOUT`: an unreachable scheduler is an
  :class:`~ggl_cli.errors.OptionError` (exit 2) naming the address within about 13 seconds.
  With no worker yet, the run waits up to :data:`WORKER_WAIT` seconds for one.
* ``--scheduler local:N``: a :class:`distributed.LocalCluster` of N worker processes (one
  thread each) started for the run and closed after it; each worker's llvmpipe gets its share
  of the cores (``LP_NUM_THREADS`` = cores // N unless set), as ``--jobs N`` does.

Files travel as Dask data keyed by their hash (``ggl-file-<sha256>``), scattered once per
run: a task names the hashes its scene needs, so Dask hands each worker each file once (and
keeps it while tasks still need it); the worker's own store keeps it after. Scattered data
lives on the worker it was sent to: when that worker dies before another copied it, the
tasks that needed it are cancelled ("lost dependencies"); :class:`Task` sends the files again
and resubmits them (at most :data:`MAX_ATTEMPTS` times). A task that was *running* on a
dying worker is rescheduled by Dask itself; one that kills workers again and again ends as
``KilledWorker`` (exit 3, as a crashed ``--jobs`` worker).
"""

from __future__ import annotations

import json
import logging
import os
import socket
import uuid
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import OptionError, RenderFailure
from .bundle import Bundle, file_sha

#: Seconds for the TCP probe of the scheduler's address.
PROBE_TIMEOUT = 5.0
#: Seconds for Dask's handshake with the scheduler (after the probe answered).
CONNECT_TIMEOUT = 8.0
#: Seconds to wait for a first worker when the scheduler has none.
WORKER_WAIT = 60.0
#: Submissions of one task (the first and the resubmissions after lost data).
MAX_ATTEMPTS = 4
#: Bytes of files read and scattered at once.
SCATTER_BYTES = 64 << 20
#: Most workers ``local:N`` starts.
MAX_LOCAL = 64
#: Seconds a ``local:N`` worker waits for its scheduler (at start, or after losing it).
ORPHAN_TIMEOUT = 60


@dataclass(frozen=True)
class Address:
    text: str                  # as given
    local: int = 0             # local:N: N; else 0
    url: str = ""              # a remote scheduler's address (tcp://host:port)


def parse_address(text: str) -> Address:
    """``local:N`` or a scheduler address; anything else is an :class:`OptionError`."""
    t = text.strip()
    if t.startswith("local:") or t == "local":
        n = t[len("local:"):] if t.startswith("local:") else ""
        if not (n.isascii() and n.isdigit()) or not 1 <= int(n) <= MAX_LOCAL:
            raise OptionError(f"--scheduler {text}: local:N starts N local workers, N from 1 to {MAX_LOCAL}")
        return Address(text, local=int(n))
    url = t if "://" in t else f"tcp://{t}"
    scheme, _, rest = url.partition("://")
    host, port = _host_port(rest)
    if scheme not in ("tcp", "tls") or not host or port is None:
        raise OptionError(f"--scheduler {text}: expected tcp://HOST:PORT (a running `dask scheduler`, port 8786 "
                          f"by default) or local:N")
    return Address(text, url=url)


def _host_port(rest: str) -> tuple[str, int | None]:
    if rest.startswith("["):                        # [v6]:port
        host, _, tail = rest[1:].partition("]")
        port_text = tail[1:] if tail.startswith(":") else ""
    else:
        host, _, port_text = rest.rpartition(":")
    if not (port_text.isascii() and port_text.isdigit()) or not 0 < int(port_text) < 65536:
        return host, None
    return host, int(port_text)


def require_distributed() -> None:
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise OptionError("--scheduler needs Dask's distributed package: pip install 'ggl[cluster]'") from None


def quiet_dask_logs(level: int = logging.CRITICAL) -> None:
    """Dask's own log lines (a lost worker, a closing comm) are not ggl's messages: off,
    unless ``--debug``. Every logger of distributed and tornado gets ``level``."""
    from ..cli.common import _DEBUG
    if _DEBUG["on"]:
        return
    names = [n for n in logging.root.manager.loggerDict if n.split(".")[0] in ("distributed", "tornado")]
    for name in ["distributed", "tornado", *names]:
        logging.getLogger(name).setLevel(level)


def probe(addr: Address) -> None:
    """A plain TCP connection to the scheduler's host and port, so that an unreachable address
    fails fast with the reason."""
    host, port = _host_port(addr.url.partition("://")[2])
    assert port is not None
    where = f"--scheduler {addr.text}"
    try:
        socket.create_connection((host, port), timeout=PROBE_TIMEOUT).close()
    except socket.gaierror as exc:
        raise OptionError(f"{where}: unknown host {host!r} ({exc.strerror or exc})") from None
    except ConnectionRefusedError:
        raise OptionError(f"{where}: connection refused: no Dask scheduler listens there (start one with "
                          f"`dask scheduler`; see docs/cluster.md)") from None
    except TimeoutError:
        raise OptionError(f"{where}: no answer within {PROBE_TIMEOUT:g} s (a firewall, or a wrong address? "
                          f"the scheduler listens on port 8786 by default)") from None
    except OSError as exc:
        raise OptionError(f"{where}: cannot connect ({exc.strerror or exc})") from None


def handshake(addr: Address) -> None:
    """Dask's handshake and an ``identity`` call, within :data:`CONNECT_TIMEOUT`: the address
    answers as a Dask scheduler (not a worker, not another service, not silence)."""
    import asyncio

    from distributed.comm import connect

    async def identity() -> dict:
        comm = await connect(addr.url, timeout=CONNECT_TIMEOUT)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    where = f"--scheduler {addr.text}"
    from concurrent.futures import ThreadPoolExecutor
    try:
        with ThreadPoolExecutor(1) as pool:      # its own event loop, whatever the caller runs
            info = pool.submit(asyncio.run, asyncio.wait_for(identity(), CONNECT_TIMEOUT)).result()
    except (TimeoutError, asyncio.TimeoutError):
        raise OptionError(f"{where}: no Dask scheduler answered within {CONNECT_TIMEOUT:g} s") from None
    except Exception as exc:
        raise OptionError(f"{where}: not a Dask scheduler ({_reason(exc)})") from None
    kind = info.get("type") if isinstance(info, dict) else None
    if kind != "Scheduler":
        what = f"a Dask {kind.lower()}" if isinstance(kind, str) else "not a Dask scheduler"
        raise OptionError(f"{where}: that is {what}, not the scheduler (give the address `dask scheduler` "
                          f"prints, port 8786 by default)")


class Session:
    """A connected client (and the LocalCluster of ``local:N``), the files sent so far (sha ->
    Dask future) and where to read them again (sha -> path)."""

    def __init__(self, addr: Address, quiet: bool = False):
        self.addr = addr
        self.quiet = quiet
        self.client: Any = None
        self.cluster: Any = None
        self.local: LocalWorkers | None = None
        self.files: dict[str, Any] = {}
        self.sources: dict[str, Path] = {}
        self.token = uuid.uuid4().hex[:12]
        self._count = 0

    # -- connecting ---------------------------------------------------------------------------

    def spawn(self) -> None:
        """``local:N``: start the worker processes now (before this process imports Dask,
        collects the files...); :meth:`open` connects them."""
        if self.addr.local and self.local is None:
            import importlib.util
            if importlib.util.find_spec("distributed") is None:
                require_distributed()
            self.local = LocalWorkers(self.addr.local)

    def open(self) -> Session:
        if not self.addr.local:
            probe(self.addr)              # before importing distributed: a refused address fails at once
        self.spawn()
        require_distributed()
        from distributed import Client
        quiet_dask_logs()
        if self.local is not None:
            self.cluster = self.local.start()
            self.client = Client(self.cluster, set_as_default=False, direct_to_workers=True)
            self.local.wait(self.client)
        else:
            if self.addr.url.startswith("tcp://"):        # tls://: Dask's security settings apply (the Client's)
                handshake(self.addr)
            try:
                self.client = Client(self.addr.url, timeout=CONNECT_TIMEOUT, set_as_default=False)
            except Exception as exc:
                raise OptionError(f"--scheduler {self.addr.text}: no Dask scheduler answered within "
                                  f"{CONNECT_TIMEOUT:g} s ({_reason(exc)})") from None
        quiet_dask_logs()
        self._check_workers()
        return self

    def _check_workers(self) -> None:
        if not self.workers():
            if not self.quiet:
                _say(f"waiting for a worker to join the scheduler at {self.where} "
                     f"(dask worker {self.where} --nthreads 1)")
            try:
                self.client.wait_for_workers(1, timeout=WORKER_WAIT)
            except Exception:
                raise OptionError(f"--scheduler {self.addr.text}: no worker joined within {WORKER_WAIT:g} s "
                                  f"(start one: dask worker {self.where} --nthreads 1)") from None
        if self.addr.local:
            return                                  # this process's own installation
        from .worker import worker_info
        try:
            infos = self.client.run(worker_info, on_error="return")
        except Exception as exc:
            raise RenderFailure(f"--scheduler {self.addr.text}: the workers did not answer ({_reason(exc)})") from None
        from .._version import __version__
        for worker, info in sorted(infos.items()):
            if isinstance(info, BaseException):
                raise OptionError(f"--scheduler {self.addr.text}: worker {worker} cannot run ggl's tasks "
                                  f"({_reason(info)}): install ggl[cluster] on every worker machine")
            if info.get("ggl") != __version__:
                _say(f"warning: worker {worker} runs ggl {info.get('ggl')}, this is ggl {__version__}: "
                     f"its images may differ (install the same version everywhere)")

    def warm_up(self, strict: bool, use_cache: bool) -> None:
        """Have every worker start its renderer (imports, GL context) now, while this process
        sends the files and the first tasks (not waited for; a failure shows in the tasks)."""
        from .worker import warm_up
        try:
            self.client.run(warm_up, strict, use_cache, wait=False)
        except Exception:
            pass

    @property
    def where(self) -> str:
        if self.client is not None:
            try:
                return str(self.client.scheduler.address)
            except Exception:
                pass
        return self.addr.url or self.addr.text

    def workers(self) -> int:
        try:
            return len(self.client.scheduler_info(n_workers=-1)["workers"])
        except TypeError:                           # older distributed: no n_workers
            return len(self.client.scheduler_info()["workers"])

    def close(self) -> None:
        for thing in (self.client, self.local if self.local is not None else self.cluster):
            if thing is None:
                continue
            try:
                thing.close()
            except Exception:
                pass
        self.client = self.cluster = self.local = None
        self.files.clear()

    def __enter__(self) -> Session:
        try:
            return self.open()
        except BaseException:
            self.close()
            raise

    def __exit__(self, *exc) -> None:
        self.close()

    # -- files --------------------------------------------------------------------------------

    def send(self, bundle: Bundle, sources: Mapping[str, Path] = {}) -> dict[str, Any]:
        """The futures of ``bundle``'s files (sha -> future), scattering those not sent yet (or
        lost with a worker)."""
        self.sources.update(sources)
        sizes = {f.sha: f.size for f in bundle.files if not _alive(self.files.get(f.sha))}
        batch: list[str] = []
        for sha in sizes:                   # in batches of at most SCATTER_BYTES (memory stays bounded)
            batch.append(sha)
            if sum(sizes[s] for s in batch) >= SCATTER_BYTES:
                self._scatter(batch)
                batch = []
        if batch:
            self._scatter(batch)
        return {f.sha: self.files[f.sha] for f in bundle.files}

    def _scatter(self, shas: list[str]) -> None:
        futures = self.client.scatter({f"ggl-file-{sha}": self._read(sha) for sha in shas})
        for key, fut in futures.items():
            self.files[key[len("ggl-file-"):]] = fut

    def _read(self, sha: str) -> bytes:
        path = self.sources[sha]
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise OptionError(f"{path}: cannot read it to send it to the workers ({exc.strerror or exc})") from None
        import hashlib
        if hashlib.sha256(data).hexdigest() != sha:
            got, _ = file_sha(path)
            if got != sha:
                raise OptionError(f"{path}: changed during the run (its content no longer matches what the "
                                  f"workers were sent)")
        return data

    # -- tasks --------------------------------------------------------------------------------

    def submit(self, spec, frame: int, label: str) -> Any:
        from .worker import render_task
        files = self.send(spec.bundle)
        self._count += 1
        return self.client.submit(render_task, spec, files, frame, key=f"ggl-{label}-{self.token}-{self._count}",
                                  pure=False)

    def lost_connection(self) -> bool:
        return self.client is None or self.client.status not in ("running", "connecting", "newly-created")

    def cancel(self, futures: Iterable[Any]) -> None:
        futs = [f for f in futures if f is not None]
        if futs and self.client is not None:
            try:
                self.client.cancel(futs)
            except Exception:
                pass


def _alive(fut: Any) -> bool:
    return fut is not None and fut.status in ("pending", "finished")


def _reason(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if isinstance(exc, MemoryError) or "allocate" in text:
        return "something else answers on that port: not Dask's protocol"
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _say(line: str) -> None:
    from ..cli.common import echo
    echo(line)


#: Dask settings of a ``local:N`` cluster (this process and its workers): no statistical
#: profiler (it samples every thread every 10 ms), slower housekeeping timers, no replica
#: trimming. Idle, they cut the cluster's own CPU use from about 10 % of a core to 2 %: on a
#: machine whose cores all render, that is frame time.
LOCAL_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.scheduler.active-memory-manager.start": False,
}


def _dask_env(config: dict[str, Any]) -> dict[str, str]:
    """Dask settings as the environment variables a ``dask worker`` process reads."""
    return {"DASK_" + key.upper().replace(".", "__").replace("-", "_"): str(value) for key, value in config.items()}


class LocalWorkers:
    """``local:N``: a scheduler in this process (a :class:`distributed.LocalCluster` without
    workers of its own) and N ``dask worker`` processes, one thread each (``--no-nanny``),
    started first thing, so that their start-up (Python, distributed, ggl, the GL context,
    through :mod:`.preload`) overlaps this process's own: they wait for the scheduler's
    address in a file. They run in their own session (a Ctrl-C in the terminal is this
    process's to handle), get their share of the cores (``LP_NUM_THREADS`` = cores // N unless
    set) and :data:`LOCAL_CONFIG`, and stop with the run (or, orphaned, after
    :data:`ORPHAN_TIMEOUT` seconds without their scheduler)."""

    def __init__(self, n: int):
        import subprocess
        import sys
        import tempfile

        from ..cli.common import _DEBUG
        self.n = n
        self.dir = Path(tempfile.mkdtemp(prefix="ggl-local-cluster-"))
        self.file = self.dir / "scheduler.json"
        self.cluster: Any = None
        env = {**os.environ, **_dask_env(LOCAL_CONFIG)}
        env.setdefault("LP_NUM_THREADS", str(max(1, (os.cpu_count() or 1) // n)))
        self.logs = [self.dir / f"worker-{i}.log" for i in range(n)]
        cmd = [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", str(self.file),
               "--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1",
               "--death-timeout", str(ORPHAN_TIMEOUT), "--preload", "ggl_cli.cluster.preload",
               "--local-directory", str(self.dir)]
        self.procs = []
        for i in range(n):
            with open(os.devnull if _DEBUG["on"] else self.logs[i], "wb") as log:
                out = None if _DEBUG["on"] else log
                self.procs.append(subprocess.Popen(cmd + ["--name", f"local-{i}"], env=env, stdin=subprocess.DEVNULL,
                                                   stdout=out, stderr=out, start_new_session=True))

    def start(self):
        """The scheduler; its address written for the workers. Returns the cluster."""
        import dask
        from distributed import LocalCluster
        dask.config.set(LOCAL_CONFIG)
        self.cluster = LocalCluster(n_workers=0, processes=True, dashboard_address=":0", host="127.0.0.1",
                                    silence_logs=logging.CRITICAL)
        tmp = self.file.with_suffix(".tmp")
        tmp.write_text(json.dumps({"address": self.cluster.scheduler_address}), encoding="utf-8")
        os.replace(tmp, self.file)
        return self.cluster

    def wait(self, client, timeout: float = WORKER_WAIT) -> None:
        """Until the N workers joined (an error if one of them stopped first)."""
        import time
        deadline = time.monotonic() + timeout
        while len(client.scheduler_info()["workers"]) < self.n:
            for proc, log in zip(self.procs, self.logs):
                if proc.poll() is not None:
                    raise RenderFailure(f"--scheduler local:{self.n}: a local Dask worker stopped as it started "
                                        f"(exit code {proc.returncode}){_last_line(log)}")
            if time.monotonic() > deadline:
                raise RenderFailure(f"--scheduler local:{self.n}: the local workers did not start within "
                                    f"{timeout:g} s")
            time.sleep(0.02)

    def close(self) -> None:
        """Stop the workers (SIGKILL: their work is done or given up, they keep nothing, and
        Dask's graceful close takes seconds), then the scheduler; remove their folder."""
        import shutil
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
        for proc in self.procs:
            proc.wait()
        if self.cluster is not None:
            try:
                self.cluster.close()
            except Exception:
                pass
            self.cluster = None
        shutil.rmtree(self.dir, ignore_errors=True)


def _last_line(log: Path) -> str:
    try:
        lines = [ln for ln in log.read_text(encoding="utf-8", errors="replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return f": {lines[-1].strip()}" if lines else ""


class Task:
    """One frame (or still) of one scene on the cluster, resubmitted when Dask cancels it
    because a dead worker took its files (see the module's docstring)."""

    def __init__(self, session: Session, spec, frame: int, label: str = "frame"):
        self.session = session
        self.spec = spec
        self.frame = frame
        self.label = label
        self.attempts = 0
        self.future: Any = None
        self.submit()

    def submit(self) -> None:
        self.attempts += 1
        self.future = self.session.submit(self.spec, self.frame, self.label)

    def take(self) -> dict[str, Any] | None:
        """The task's result (blocking until it is done), or None after resubmitting it."""
        from distributed import KilledWorker
        try:
            return self.future.result()
        except KilledWorker as exc:
            return {"ok": False, "code": 3, "diagnostics": [], "killed": True, "internal": str(exc)}
        except Exception as exc:
            if self.session.lost_connection() or getattr(exc, "reason", "") == "scheduler-connection-lost":
                raise RenderFailure(f"lost the connection to the Dask scheduler at {self.session.where}") from None
            if self.attempts >= MAX_ATTEMPTS:
                raise RenderFailure(f"frame {self.frame} failed on the cluster {self.attempts} times "
                                    f"({_reason(exc)})") from None
            self.submit()
            return None

    def result(self) -> dict[str, Any]:
        while True:
            got = self.take()
            if got is not None:
                return got

    def release(self) -> None:
        self.future = None


__all__ = ["Address", "Session", "Task", "handshake", "parse_address", "probe", "quiet_dask_logs",
           "require_distributed"]
