"""The ``repro`` command for subprocess tests, without 2-3 CPU-seconds of imports per call.

A fresh ``repro`` process spends most of a refused or tiny run importing numpy, pandas, scipy,
scikit-learn, Hydra and the package. One *warm* server process per pytest worker imports them
once; every command is then a ``fork()`` of it that sets argv, cwd, environment and standard
streams and calls ``repro.app.cli:main`` as the console script does (``sys.exit(main())``), then
exits as the interpreter does as far as can be observed (non-daemon threads joined, atexit
handlers run, stdio flushed) but skips tearing down its modules. The child is a real process in
its own session: its exit status (negative for a signal), its stdout/stderr and its peak RSS
(``os.wait4``) are what the test sees.

The server imports only what every Hydra command imports anyway; MLflow, robosuite, MuJoCo,
OpenCV, matplotlib and jinja2 stay for the child to import (tests check that some commands never
load them). Variables that the preloaded libraries read only when imported (e.g.
``OPENBLAS_NUM_THREADS``) keep the values of the test process when the server started; none of
repro's own variables is read at import. ``REPRO_TEST_COLD_CLI=1`` runs each command as a fresh
process instead.
"""
from __future__ import annotations

import atexit
import json
import os
import signal
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

REPRO = Path(sys.executable).with_name("repro")

# Runs in the server: reads one JSON request per line, forks, answers the child's pid and then
# its exit status and peak RSS (KiB). Requests come one at a time (one pytest worker each).
_SERVER = r"""
import atexit, json, os, sys, threading, traceback
import numpy, pandas, scipy.stats, sklearn.base, hydra, omegaconf  # noqa: F401  (the warm part)
import importlib, importlib.util, pkgutil
import repro.app.cli, repro.app.jobs, repro.run.pipeline  # noqa: F401
# what a run command loads besides (whichever of them this version of the package has)
for _name in ("repro.app.cli_tasks", "repro.app.cli_help", "repro.app.launcher", "repro.app.sweep", "repro.config.validation"):
    if importlib.util.find_spec(_name) is not None:
        importlib.import_module(_name)
import hydra._internal.core_plugins, hydra_plugins  # the modules Hydra's plugin scan imports (not the scan)
for _pkg in (hydra._internal.core_plugins, hydra_plugins):
    for _mod in pkgutil.walk_packages(_pkg.__path__, _pkg.__name__ + "."):
        importlib.import_module(_mod.name)
import antlr4.LL1Analyzer, email.parser  # noqa: F401  (override parsing, importlib.metadata)
_never = [m for m in ("mlflow", "robosuite", "mujoco", "cv2", "matplotlib", "jinja2") if m in sys.modules]
if _never:
    sys.exit(f"warm repro server: preloading pulled in {_never}; they must stay lazy")
import gc
gc.freeze()  # the imported objects out of the collector's reach: a child's collections copy no pages of them
commands, answers = sys.stdin, os.fdopen(os.dup(1), "w", buffering=1)
for line in commands:
    req = json.loads(line)
    pid = os.fork()
    if pid == 0:
        os.setsid()
        answers.close()
        for fd, path, flags in ((0, os.devnull, os.O_RDONLY), (1, req["stdout"], os.O_WRONLY | os.O_TRUNC),
                                (2, req["stderr"], os.O_WRONLY | os.O_TRUNC)):
            target = os.open(path, flags)
            os.dup2(target, fd)
            os.close(target)
        sys.stdin = open(0, closefd=False)
        os.chdir(req["cwd"])
        os.environ.clear()
        os.environ.update(req["env"])
        sys.argv = [req["exe"], *req["argv"]]
        sys.path.insert(0, os.path.dirname(req["exe"]))
        del commands, answers, line, req, pid
        try:  # as the console script: sys.exit(main())
            code = repro.app.cli.main()
        except SystemExit as exc:
            code = exc.code
        except BaseException:
            traceback.print_exc()  # what the interpreter prints for an uncaught exception
            code = 1
        if code is not None and not isinstance(code, int):
            print(code, file=sys.stderr)
            code = 1
        # The interpreter's exit as far as anyone can see it: non-daemon threads joined, atexit
        # callbacks run (logging.shutdown, MLflow's end of run), stdio flushed; then leave without
        # tearing the modules down (~0.4 CPU-s in a forked copy of numpy, pandas and sklearn).
        threading._shutdown()
        atexit._run_exitfuncs()
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        os._exit((code or 0) & 0xFF)
    print(json.dumps({"pid": pid}), file=answers)
    _, status, usage = os.wait4(pid, 0)
    print(json.dumps({"returncode": os.waitstatus_to_exitcode(status), "max_rss_kib": usage.ru_maxrss}),
          file=answers)
"""


@dataclass
class Completed:
    """What a finished ``repro`` command left: as :class:`subprocess.CompletedProcess`, plus its
    peak resident memory."""

    args: list[str]
    returncode: int
    stdout: str
    stderr: str
    max_rss_kib: int


class _Server:
    def __init__(self) -> None:
        # -P: no working directory at the head of sys.path (the child puts the script's directory
        # there, as the console script has it)
        self.proc = subprocess.Popen([sys.executable, "-P", "-c", _SERVER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, start_new_session=True, cwd=tempfile.gettempdir())
        self._buffer = b""  # answers read from the pipe but not yet returned (os.read, no text buffer)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def run(self, args: list[str], *, cwd: Path, env: dict[str, str], timeout: float) -> Completed:
        with tempfile.TemporaryDirectory(prefix="repro-warm-") as d:
            out, err = Path(d) / "stdout", Path(d) / "stderr"
            out.touch()
            err.touch()
            request = {"argv": list(args), "cwd": str(cwd), "env": env, "exe": str(REPRO),
                       "stdout": str(out), "stderr": str(err)}
            self.proc.stdin.write(json.dumps(request) + "\n")
            self.proc.stdin.flush()
            pid = json.loads(self._readline(timeout=300))["pid"]  # the first answer waits for the imports
            try:
                done = json.loads(self._readline(timeout=timeout))
            except TimeoutError:
                os.killpg(pid, signal.SIGKILL)
                self._readline(timeout=60)
                raise subprocess.TimeoutExpired([str(REPRO), *args], timeout) from None
            return Completed([str(REPRO), *args], done["returncode"], out.read_text(errors="replace"),
                             err.read_text(errors="replace"), done["max_rss_kib"])

    def _readline(self, *, timeout: float) -> str:
        import selectors
        import time

        deadline = time.monotonic() + timeout
        fd = self.proc.stdout.fileno()
        while b"\n" not in self._buffer:
            with selectors.DefaultSelector() as sel:
                sel.register(fd, selectors.EVENT_READ)
                if not sel.select(max(0.0, deadline - time.monotonic())):
                    raise TimeoutError
            chunk = os.read(fd, 65536)
            if not chunk:
                raise RuntimeError(f"warm repro server ended (exit {self.proc.wait()}); see its stderr above")
            self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\n", 1)
        return line.decode()

    def close(self) -> None:
        if self.alive():
            self.proc.stdin.close()
            self.proc.wait(timeout=30)


_server: _Server | None = None


def run_repro(*args: str, cwd: Path, env: dict[str, str] | None = None, timeout: float = 600) -> Completed:
    """Run ``repro ARGS`` in a child process with ``os.environ`` updated by ``env``.

    Parameters
    ----------
    *args : str
        The command line after ``repro``.
    cwd : Path
        The child's working directory.
    env : dict, optional
        Variables set (over this process's environment) for the child.
    timeout : float
        Seconds before the child's process group is killed and
        :class:`subprocess.TimeoutExpired` raised.
    """
    global _server
    full_env = {**os.environ, **(env or {})}
    if os.environ.get("REPRO_TEST_COLD_CLI") == "1":
        return _run_cold(list(args), cwd=cwd, env=full_env, timeout=timeout)
    if _server is None or not _server.alive():
        _server = _Server()
        atexit.register(_server.close)
    return _server.run(list(args), cwd=cwd, env=full_env, timeout=timeout)


# Launches its argv[2:] and writes that child's exit status and peak RSS (KiB) to argv[1]: a child forked from
# the test process itself would report the test process's size at the fork as its peak (Linux
# keeps the pre-exec high-water mark), so the measured child is forked from this small one.
_LAUNCHER = """
import os, sys
pid = os.fork()
if pid == 0:
    os.execv(sys.argv[2], sys.argv[2:])
_, status, usage = os.wait4(pid, 0)
with open(sys.argv[1], "w") as fh:
    fh.write(f"{os.waitstatus_to_exitcode(status)} {usage.ru_maxrss}")
"""


def _run_cold(args: list[str], *, cwd: Path, env: dict[str, str], timeout: float) -> Completed:
    with tempfile.TemporaryDirectory(prefix="repro-cold-") as d:
        rss = Path(d) / "status"
        proc = subprocess.Popen([sys.executable, "-c", _LAUNCHER, str(rss), str(REPRO), *args], cwd=cwd, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            raise
        code, max_rss = (int(v) for v in rss.read_text().split())
        return Completed([str(REPRO), *args], code, out, err, max_rss)
