"""Fresh interpreters for the import checks, one fork each (a test helper, not a test module).

A check that a command or a code path imports no heavy package needs a process that
has imported nothing yet. Starting ``python`` for each such check pays the
interpreter's start-up and numpy every time, and python-control (about 1.8 CPU-s)
for each check whose code simulates. Here a server process per preload (numpy
alone, or numpy and python-control: forked from the numpy server, which has started
the interpreter, imported numpy and compiled the package already) starts once,
imports its preload and nothing of lazyveh_ctrl, and forks one child per check:
the child runs the check's code (or ``python -m lazyveh_ctrl ARGV``, as ``-m``
does, through :func:`runpy.run_module`) from that state, records the modules it
ends with, and exits through the interpreter's own shutdown with the exit code a
process would have. Before each
fork the server moves its objects into the collector's permanent generation
(:func:`gc.freeze`): the child's collections and its shutdown then leave the
server's objects alone instead of writing to, and so copying, every page they are
on (a child of the python-control server took 0.36 CPU-s to exit, now 0.07).

The preloaded modules are in every child's ``modules``: a check that a package is
*not* imported cannot pass because the server imported it (it would fail). A check
that a package *is* imported must run on a server that does not preload it.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import tempfile

_SERVER = r"""
import gc, json, os, runpy, sys, traceback

for name in sys.argv[1:]:
    __import__(name)
assert not any(m.split(".")[0] == "lazyveh_ctrl" for m in sys.modules)

# The package's byte code, compiled once here for every child, as a .pyc would be
# (PYTHONDONTWRITEBYTECODE leaves none): a source that differs is compiled as usual.
import importlib.machinery, importlib.util

compiled = {}
for folder, _, files in os.walk(os.path.dirname(importlib.util.find_spec("lazyveh_ctrl").origin)):
    for file in files:
        if file.endswith(".py"):
            path = os.path.join(folder, file)
            with open(path, "rb") as f:
                data = f.read()
            compiled[path] = (data, compile(data, path, "exec", dont_inherit=True))
source_to_code = importlib.machinery.SourceFileLoader.source_to_code


def cached_source_to_code(self, data, path, *, _optimize=-1):
    hit = compiled.get(path)
    if hit is not None and _optimize == -1 and hit[0] == data:
        return hit[1]
    return source_to_code(self, data, path, _optimize=_optimize)


importlib.machinery.SourceFileLoader.source_to_code = cached_source_to_code
assert not any(m.split(".")[0] == "lazyveh_ctrl" for m in sys.modules)


def serve(requests, replies):
    # One request a line: a check, in a forked child; or ("serve") a server that
    # preloads more, forked from this one: what this one preloaded stays preloaded.
    replies.write(json.dumps(sorted(sys.modules)) + "\n")
    replies.flush()
    servers = []
    for line in requests:
        request = json.loads(line)
        # Everything the server holds into the collector's permanent generation: the
        # child's collections (and its shutdown's) then skip those objects instead of
        # touching, and so copying, every page of the parent they live on.
        gc.freeze()
        pid = os.fork()
        if pid == 0 and "serve" in request:  # a server that preloads more, on two FIFOs
            requests.close()
            replies.close()
            for name in request["serve"]:
                __import__(name)
            assert not any(m.split(".")[0] == "lazyveh_ctrl" for m in sys.modules)
            with open(request["requests"]) as mine, open(request["replies"], "w") as out:
                serve(mine, out)
            sys.exit(0)
        if pid == 0:
            requests.close()
            replies.close()
            for fd, path in ((1, request["stdout"]), (2, request["stderr"])):
                os.dup2(os.open(path, os.O_WRONLY | os.O_TRUNC), fd)
            code = 0
            try:
                if request["argv"] is not None:
                    sys.argv = ["lazyveh_ctrl", *request["argv"]]
                    runpy.run_module("lazyveh_ctrl", run_name="__main__", alter_sys=True)
                else:
                    sys.argv = ["-c"]
                    exec(compile(request["code"], "<string>", "exec"), {"__name__": "__main__"})
            except SystemExit as exc:
                code = exc.code
            except BaseException:
                traceback.print_exc()
                code = 1
            with open(request["modules"], "w") as f:
                json.dump(sorted(sys.modules), f)
            sys.exit(code)
        if "serve" in request:  # waited for at the end, so its CPU is counted
            servers.append(pid)
            replies.write(json.dumps(pid) + "\n")
            replies.flush()
            continue
        _, status, usage = os.wait4(pid, 0)
        cpu = usage.ru_utime + usage.ru_stime
        replies.write(json.dumps([os.waitstatus_to_exitcode(status), cpu]) + "\n")
        replies.flush()
    for pid in servers:
        os.waitpid(pid, 0)


requests = os.fdopen(os.dup(0), "r")
replies = os.fdopen(os.dup(1), "w")
os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
serve(requests, replies)
"""


@dataclasses.dataclass(frozen=True)
class Run:
    """What one fresh process did: exit code, output, every module it had imported, CPU-s."""

    returncode: int
    stdout: str
    stderr: str
    modules: frozenset
    cpu: float


class _Server:
    """A server process: ``python -c _SERVER`` with ``preload``, or forked from ``parent``."""

    def __init__(self, preload, parent=None):
        if parent is None:
            self.proc = subprocess.Popen([sys.executable, "-c", _SERVER, *preload],
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                         text=True)
            self.requests, self.replies = self.proc.stdin, self.proc.stdout
        else:  # what parent preloaded, then the rest of preload, on two FIFOs
            self.proc, self._fifos = None, tempfile.mkdtemp(prefix="fresh-server-")
            fifos = [os.path.join(self._fifos, k) for k in ("requests", "replies")]
            for path in fifos:
                os.mkfifo(path)
            extra = [name for name in preload if name not in parent.preloaded]
            parent.requests.write(json.dumps({"serve": extra, "requests": fifos[0],
                                              "replies": fifos[1]}) + "\n")
            parent.requests.flush()
            parent.replies.readline()  # the new server's pid
            self.requests, self.replies = open(fifos[0], "w"), open(fifos[1])
        line = self.replies.readline()
        if not line:
            raise RuntimeError(f"the fresh-python server for {preload} did not start")
        self.preloaded = frozenset(json.loads(line))

    def run(self, code, argv):
        with tempfile.TemporaryDirectory(prefix="fresh-") as tmp:
            paths = {k: os.path.join(tmp, k) for k in ("stdout", "stderr", "modules")}
            for path in paths.values():
                open(path, "w").close()
            self.requests.write(json.dumps({"code": code, "argv": argv, **paths}) + "\n")
            self.requests.flush()
            returncode, cpu = json.loads(self.replies.readline())
            text = {}
            for key, path in paths.items():
                with open(path) as f:
                    text[key] = f.read()
        modules = json.loads(text["modules"]) if text["modules"] else []
        return Run(returncode, text["stdout"], text["stderr"], frozenset(modules), cpu)

    def close(self):
        self.requests.close()
        if self.proc is not None:  # it waits for the servers forked from it
            self.proc.wait()
        else:
            self.replies.read()  # to its end: the server has finished
            import shutil

            shutil.rmtree(self._fifos, ignore_errors=True)
        self.replies.close()


class FreshPython:
    """Run code or the CLI as a fresh process would, forked from a server per preload.

    ``run(code, preload=("control",))`` is ``python -c code`` with numpy and
    python-control already imported; ``cli(argv)`` is ``python -m lazyveh_ctrl argv``.
    numpy is always preloaded (every lazyveh_ctrl path imports it).
    """

    def __init__(self):
        self._servers = {}

    def _server(self, preload):
        key = ("numpy", *preload)
        if key not in self._servers:  # more than numpy: forked from the numpy server
            parent = self._server(()) if preload else None
            self._servers[key] = _Server(key, parent)
        return self._servers[key]

    def run(self, code, preload=()):
        return self._server(tuple(preload)).run(code, None)

    def cli(self, argv, preload=()):
        return self._server(tuple(preload)).run(None, list(argv))

    def close(self):
        for server in reversed(list(self._servers.values())):  # the forked ones first
            server.close()
