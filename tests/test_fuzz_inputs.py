"""Property-based fuzz of the front door (issue #12): mutated valid specs and URDFs.

The contract checked for every mutated input:

* ``load_spec(path)`` returns a spec or raises :class:`SpecError` (any other exception is a bug),
  within ``LOAD_TIMEOUT`` seconds and ``LOAD_MEMORY`` bytes, and a SpecError reads
  ``file:line key.path=value: reason`` on one line.
* ``modelgen build SPEC --out DIR --no-c [--no-verify]`` returns 0 or 2 (1 means "disagrees with
  Pinocchio", which a mutated spec must not reach: it is a failure here), never raises, prints no
  ``Traceback`` and no internal error, finishes within ``BUILD_TIMEOUT`` seconds; on exit 2 stderr
  carries one readable ``error: file:line key.path=value: reason`` line per error naming the spec
  (or its URDF), and an existing output folder (built once per session from the valid bases) is
  byte-identical afterwards (all files but ``__pycache__`` and ``*.so``).

Every input runs in a forked child process (loads: in one long-lived forked worker, replaced after
any failure) that the parent kills at the deadline: a formula such as ``9**9**9`` or an alias bomb
may hang inside C code that holds the GIL, where neither a watchdog thread nor ``signal.alarm`` in
the same process can interrupt it. The budgets are CPU seconds of the call (so that a busy CI
machine does not turn a slow call into a "hang"); the child is killed after ``WALL_SLACK`` times
the budget in wall time. The child also runs under an address-space limit (``RLIMIT_AS``) and its
peak RSS is checked. Formulas and YAML tags that would create a canary file if executed check that
nothing is ever run. Exit-0 builds are checked to have written Python, JSON and C that parse.

Inputs are VALID bases (``tests/fuzz_data/``, the shipped ``specs/*.yaml`` and the finger_edu URDF
of example-robot-data) mutated by Hypothesis strategies: values replaced by other types, keys
deleted, duplicated or invented, formulas, tricky names (renamed consistently so that the rest of
the spec stays valid), structural breakage (cycles, couplings, actuation maps), YAML anchors,
aliases, merge keys, tags and bombs, byte-level corruption, and URDF attribute, element and
DOCTYPE mutations. ``derandomize=True`` makes every CI run the same.

Budget: about a minute on two cores. ``FUZZ_EXAMPLES=N`` runs N examples per loader-level test
(default 300) and scales the build-level counts by the same factor; ``FUZZ_SHRINK=0/1`` turns
Hypothesis' shrinking off/on (default: on, except when ``CI`` is set, where a hanging input would
otherwise be retried at full timeout many times).
"""

from __future__ import annotations

import difflib
import functools
import gc
import hashlib
import io
import json
import keyword
import math
import os
import re
import resource
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback
import unicodedata
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, Phase, given, note, settings
from hypothesis import strategies as st

from modelgen.cli import main
from modelgen.errors import SpecError
from modelgen.spec.load import load_spec

for _module in (
    "modelgen.build",
    "modelgen.derive",
    "modelgen.codegen.package",
    "modelgen.crosscheck.verify",
    "modelgen.spec.urdf",
    "pinocchio",
):  # imported once here, not in every forked child
    try:
        __import__(_module)
    except Exception:
        pass

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "fuzz_data"

LOAD_TIMEOUT = 2.0  # s, one load_spec
BUILD_TIMEOUT = 20.0  # s, one `modelgen build` of one spec
WALL_SLACK = 3.0  # a call is killed after WALL_SLACK x its CPU-time budget of wall time (a busy machine)
LOAD_MEMORY = 1 << 30  # bytes of address space a load may add (RLIMIT_AS of the child)
LOAD_RSS_GROWTH = 256 << 20  # bytes of resident memory a load may add
BUILD_MEMORY = 4 << 30
MAX_LINE = 500  # characters of one error line
# a file that formulas and YAML tags try to create: it exists only if an input was executed
CANARY = Path(tempfile.gettempdir()) / f"modelgen-fuzz-canary-{os.getpid()}"

LOADER_EXAMPLES = 300
_requested = int(os.environ.get("FUZZ_EXAMPLES", "0") or 0)
_scale = max(1.0, _requested / LOADER_EXAMPLES) if _requested else 1.0
_shrink = os.environ.get("FUZZ_SHRINK", "0" if os.environ.get("CI") else "1") != "0"


def fuzz_settings(default_examples: int):
    """Fixed example count (scaled by FUZZ_EXAMPLES), reproducible, no deadline."""
    phases = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target] + ([Phase.shrink] if _shrink else [])
    return settings(
        max_examples=max(1, round(default_examples * _scale)),
        deadline=None,
        derandomize=True,
        database=None,
        phases=phases,
        print_blob=False,
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.data_too_large,
            HealthCheck.filter_too_much,
            HealthCheck.large_base_example,
        ],
    )


# --------------------------------------------------------------------------------------------
# Running one input in a forked child with a deadline and a memory limit
# --------------------------------------------------------------------------------------------


@dataclass
class Outcome:
    status: str  # "returned", "raised", "timeout" or "crashed"
    value: object = None  # what the call returned
    exc_type: str = ""
    exc_message: str = ""
    is_spec_error: bool = False
    where: str = ""  # the last traceback frame: file:line in function
    where_modelgen: str = ""  # the last frame inside modelgen/
    traceback: str = ""
    stdout: str = ""
    stderr: str = ""
    fd_output: str = ""  # written to the file descriptors 1 and 2 directly (C code)
    seconds: float = 0.0
    cpu: float = 0.0  # CPU seconds of the call (the deadline is in CPU time: robust to a busy machine)
    rss_growth: int = 0  # bytes
    detail: str = ""

    def summary(self) -> str:
        if self.status == "returned":
            return f"returned {self.value!r} in {self.seconds:.2f} s"
        if self.status == "raised":
            return f"raised {self.exc_type}: {self.exc_message[:300]} (at {self.where})"
        return f"{self.status} after {self.seconds:.2f} s {self.detail}".strip()


def _frame(fs) -> str:
    name = fs.filename
    for prefix in (str(ROOT) + os.sep, sys.prefix + os.sep):
        if name.startswith(prefix):
            name = name[len(prefix) :]
    return f"{name}:{fs.lineno} in {fs.name}"


def _vm_size() -> int:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _rss() -> int:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _record(fn) -> dict:
    """Call ``fn()`` with stdout and stderr captured; describe what happened (for an Outcome)."""
    out_buf, err_buf = io.BytesIO(), io.BytesIO()
    saved = sys.stdout, sys.stderr
    # like a UTF-8 terminal: stdout is strict, stderr replaces what it cannot encode
    out_w = io.TextIOWrapper(out_buf, encoding="utf-8", errors="strict", write_through=True)
    err_w = io.TextIOWrapper(err_buf, encoding="utf-8", errors="backslashreplace", write_through=True)
    sys.stdout, sys.stderr = out_w, err_w
    cpu0 = time.process_time()
    try:
        rec = {"status": "returned", "value": fn()}
    except BaseException as exc:
        tb = traceback.extract_tb(exc.__traceback__)
        ours = [f for f in tb if f"{os.sep}modelgen{os.sep}" in f.filename]
        try:
            message = str(exc)
        except Exception:
            message = "<str() failed>"
        rec = {
            "status": "raised",
            "exc_type": f"{type(exc).__module__}.{type(exc).__qualname__}",
            "exc_message": message[:5000],
            "is_spec_error": isinstance(exc, SpecError),
            "where": _frame(tb[-1]) if tb else "",
            "where_modelgen": _frame(ours[-1]) if ours else "",
            "traceback": "".join(traceback.format_exception(exc))[-8000:],
        }
    finally:
        sys.stdout, sys.stderr = saved
    rec["cpu"] = time.process_time() - cpu0
    rec["stdout"] = out_buf.getvalue().decode("utf-8", "backslashreplace")[-50000:]
    rec["stderr"] = err_buf.getvalue().decode("utf-8", "backslashreplace")[-50000:]
    out_w.detach()
    err_w.detach()
    return rec


def _limit_memory(extra: int | None):
    limit = resource.getrlimit(resource.RLIMIT_AS)
    if extra:
        resource.setrlimit(resource.RLIMIT_AS, (_vm_size() + extra, limit[1]))
    return limit


def _child(fn, result_path: str, fd_path: str, memory: int | None) -> None:
    """Runs in the forked child: call ``fn`` and write an Outcome as JSON. Never returns."""
    try:
        fd = os.open(fd_path, os.O_WRONLY | os.O_TRUNC)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        os.close(fd)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        limit = _limit_memory(memory)
        rec = _record(fn)
        resource.setrlimit(resource.RLIMIT_AS, limit)
        with open(result_path, "w") as fh:
            json.dump(rec, fh, default=repr)
    finally:
        os._exit(0)


def _over_budget(out: Outcome, timeout: float) -> Outcome:
    """A call that finished but used more than ``timeout`` CPU seconds counts as a hang."""
    if out.status in ("returned", "raised") and out.cpu > timeout:
        return Outcome(
            "timeout",
            seconds=out.seconds,
            cpu=out.cpu,
            stdout=out.stdout,
            stderr=out.stderr,
            fd_output=out.fd_output,
            rss_growth=out.rss_growth,
            detail=f"(used {out.cpu:.2f} s of CPU, more than {timeout:g} s; then {out.summary()})",
        )
    return out


def run_isolated(fn, timeout: float, memory: int | None = None, slack: float = WALL_SLACK) -> Outcome:
    """Call ``fn()`` in a forked child: at most ``timeout`` CPU seconds, killed after ``slack``
    times that in wall time."""
    fd, result_path = tempfile.mkstemp(prefix="fuzz-result-", suffix=".json")
    os.close(fd)
    fd, fd_path = tempfile.mkstemp(prefix="fuzz-fd-", suffix=".txt")
    os.close(fd)
    sys.stdout.flush()
    sys.stderr.flush()
    rss0 = _rss()
    gc.freeze()  # the child's collector then leaves the parent's objects (and their pages) alone
    ready, done = os.pipe()  # `done` closes when the child exits: a wake-up without polling
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:
        os.close(ready)
        _child(fn, result_path, fd_path, memory)
    os.close(done)
    try:
        finished = bool(select.select([ready], [], [], timeout * slack)[0])
    finally:
        os.close(ready)
    timed_out = False
    if not finished:
        os.kill(pid, signal.SIGKILL)
        timed_out = True
    _, status, usage = os.wait4(pid, 0)
    seconds = time.monotonic() - t0
    try:
        fd_output = Path(fd_path).read_bytes().decode("utf-8", "backslashreplace")[-50000:]
        text = Path(result_path).read_text()
        rec = json.loads(text) if text else None
    finally:
        os.unlink(result_path)
        os.unlink(fd_path)
    growth = max(0, usage.ru_maxrss * 1024 - rss0)
    if timed_out:
        return Outcome(
            "timeout",
            seconds=seconds,
            fd_output=fd_output,
            rss_growth=growth,
            detail=f"(killed after {timeout * slack:g} s)",
        )
    if rec is None:
        how = (
            f"killed by signal {os.WTERMSIG(status)}"
            if os.WIFSIGNALED(status)
            else f"exit status {os.WEXITSTATUS(status)} without a result"
        )
        return Outcome("crashed", seconds=seconds, fd_output=fd_output, rss_growth=growth, detail=how)
    return _over_budget(Outcome(seconds=seconds, fd_output=fd_output, rss_growth=growth, **rec), timeout)


def _hwm() -> int:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def _reset_hwm() -> None:
    try:
        Path("/proc/self/clear_refs").write_text("5")  # Linux: restart the peak-RSS count here
    except OSError:
        pass


def _read_exact(fd: int, n: int, deadline: float | None = None) -> bytes | None:
    """``n`` bytes from ``fd``; None at end of file; raises TimeoutError past ``deadline``."""
    chunks, got = [], 0
    while got < n:
        if deadline is not None:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                raise TimeoutError
        chunk = os.read(fd, n - got)
        if not chunk:
            return None
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _load_summary(path: str) -> str:
    spec = load_spec(path)
    return f"spec {type(spec).__name__} {getattr(spec, 'name', '?')!r}"


def _worker_loop(rx: int, tx: int, memory: int) -> None:
    """The load worker: read spec paths, answer with Outcome records. Never returns."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.dup2(null, 2)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        _limit_memory(memory)
        while True:
            header = _read_exact(rx, 4)
            if header is None:
                break
            path = _read_exact(rx, int.from_bytes(header, "little")).decode()
            _reset_hwm()
            before = _hwm()
            rec = _record(lambda path=path: _load_summary(path))
            rec["rss_growth"] = max(0, _hwm() - before)
            data = json.dumps(rec, default=repr).encode()
            _write_all(tx, len(data).to_bytes(4, "little") + data)
    finally:
        os._exit(0)


class LoadWorker:
    """A forked process that runs ``load_spec`` calls one after another, so that a load costs no
    fork. It is killed at a call's deadline and replaced after a hang, a crash, an exception
    other than SpecError or too much memory."""

    def __init__(self, memory: int = LOAD_MEMORY):
        self.memory, self.pid = memory, None

    def _start(self) -> None:
        gc.freeze()
        task_r, task_w = os.pipe()
        result_r, result_w = os.pipe()
        pid = os.fork()
        if pid == 0:
            os.close(task_w)
            os.close(result_r)
            _worker_loop(task_r, result_w, self.memory)
        os.close(task_r)
        os.close(result_w)
        self.pid, self.tx, self.rx = pid, task_w, result_r

    def stop(self) -> int | None:
        if self.pid is None:
            return None
        try:
            os.kill(self.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        _, status = os.waitpid(self.pid, 0)
        os.close(self.tx)
        os.close(self.rx)
        self.pid = None
        return status

    def load(self, path: Path, timeout: float = LOAD_TIMEOUT) -> Outcome:
        if self.pid is None:
            self._start()
        payload = str(path).encode()
        t0 = time.monotonic()
        try:
            _write_all(self.tx, len(payload).to_bytes(4, "little") + payload)
            header = _read_exact(self.rx, 4, t0 + timeout * WALL_SLACK)
            data = (
                _read_exact(self.rx, int.from_bytes(header, "little"), t0 + timeout * WALL_SLACK + 5)
                if header
                else None
            )
        except TimeoutError:
            self.stop()
            return Outcome(
                "timeout", seconds=time.monotonic() - t0, detail=f"(killed after {timeout * WALL_SLACK:g} s)"
            )
        except BrokenPipeError:
            data = None
        seconds = time.monotonic() - t0
        if data is None:
            status = self.stop()
            how = (
                f"killed by signal {os.WTERMSIG(status)}"
                if status is not None and os.WIFSIGNALED(status)
                else "exited without a result"
            )
            return Outcome("crashed", seconds=seconds, detail=how)
        out = _over_budget(Outcome(seconds=seconds, **json.loads(data)), timeout)
        if (out.status != "returned" and not out.is_spec_error) or out.rss_growth > LOAD_RSS_GROWTH:
            self.stop()  # a fresh worker for the next input
        return out


_WORKER = LoadWorker()


# --------------------------------------------------------------------------------------------
# The contract
# --------------------------------------------------------------------------------------------


@dataclass
class Violation:
    kind: str
    detail: str
    key: str = ""  # groups violations of one cause (exception type and place, or message shape)


class ContractViolation(AssertionError):
    """A mutated input broke the front door's contract (subclasses: one per kind, so that
    Hypothesis reports each kind as a distinct bug)."""


class Hang(ContractViolation):
    pass


class Crash(ContractViolation):
    pass


class UnexpectedException(ContractViolation):
    pass


class BadExitCode(ContractViolation):
    pass


class OutputChanged(ContractViolation):
    pass


class TracebackPrinted(ContractViolation):
    pass


class InternalError(ContractViolation):
    pass


class TooMuchMemory(ContractViolation):
    pass


class BadMessage(ContractViolation):
    pass


class ErrorNotOnStderr(ContractViolation):
    pass


class InputExecuted(ContractViolation):
    pass


class GeneratedCodeBroken(ContractViolation):
    pass


KINDS = {
    "executed": InputExecuted,
    "hang": Hang,
    "crash": Crash,
    "exception": UnexpectedException,
    "exit-code": BadExitCode,
    "output-changed": OutputChanged,
    "traceback": TracebackPrinted,
    "internal-error": InternalError,
    "generated": GeneratedCodeBroken,
    "memory": TooMuchMemory,
    "message": BadMessage,
    "stderr": ErrorNotOnStderr,
}

_BIDI = set("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069\u2028\u2029\ufeff")
_ERROR_LINE = re.compile(r"^(?:\[\d+/\d+\] )?error: (?P<msg>.*)$")
_WARNING_LINE = re.compile(r"^(?:\[\d+/\d+\] )?warning: \S")
_SUMMARY_LINE = re.compile(r"^built \d+, up to date \d+, failed \d+$")


def _unreadable(text: str) -> str | None:
    for ch in text:
        if ch in _BIDI or (unicodedata.category(ch) == "Cc" and ch != "\t"):
            return f"control character {ch!r}"
    return None


def message_problems(message: str, files: dict[str, int]) -> list[tuple[str, str]]:
    """Why ``message`` (one SpecError as printed, without ``error: ``) is not a readable
    ``file:line key.path=value: reason``, as (category, detail) pairs; ``files`` maps the accepted
    file names to their line counts."""
    problems = []
    if len(message) > MAX_LINE:
        problems.append((f"longer than {MAX_LINE} characters", f"{len(message)} characters"))
    bad = _unreadable(message)
    if bad:
        problems.append(("contains a control character", bad))
    named = next(
        (f for f in sorted(files, key=len, reverse=True) if message.startswith(f + ":") or message.startswith(f + " ")),
        None,
    )
    if named is None:
        problems.append(("does not start with the spec (or URDF) file", ""))
        return problems
    m = re.match(r"(?::(?P<line>\d+))? (?P<rest>.*)$", message[len(named) :], re.S)
    if not m or ": " not in m.group("rest") or not m.group("rest").split(": ", 1)[0].strip():
        problems.append(("not of the form 'file:line key.path=value: reason'", ""))
    elif not m.group("rest").rsplit(": ", 1)[-1].strip():
        problems.append(("empty reason", ""))
    if m and m.group("line") is not None:
        line = int(m.group("line"))
        if not 1 <= line <= files[named] + 1:
            problems.append(("line number outside the file", f"line {line} of {files[named]}"))
    return problems


def _executed() -> list[Violation]:
    if CANARY.exists():
        CANARY.unlink()
        return [Violation("executed", f"the input created {CANARY}: a formula or a YAML tag was executed", "executed")]
    return []


def check_load(out: Outcome, files: dict[str, int]) -> list[Violation]:
    """The loader-level contract for one outcome of ``load_spec``."""
    v: list[Violation] = _executed()
    if out.status == "timeout":
        v.append(Violation("hang", f"load_spec took more than {LOAD_TIMEOUT} s {out.detail}", "timeout"))
    elif out.status == "crashed":
        v.append(Violation("crash", out.detail, out.detail))
    elif out.status == "raised" and not out.is_spec_error:
        v.append(
            Violation(
                "exception",
                f"{out.exc_type}: {out.exc_message[:500]}\n{out.traceback[-3000:]}",
                f"{out.exc_type} at {out.where_modelgen or out.where}",
            )
        )
    elif out.status == "raised":
        for category, detail in message_problems(out.exc_message, files):
            v.append(Violation("message", f"{category} {detail}: {out.exc_message[:700]!r}", category))
    if out.rss_growth > LOAD_RSS_GROWTH:
        v.append(Violation("memory", f"resident memory grew by {out.rss_growth >> 20} MiB", "rss"))
    return v


def check_build(out: Outcome, files: dict[str, int], changed: str | None) -> list[Violation]:
    """The CLI-level contract for one outcome of ``main(['build', ...])``; ``changed`` describes how
    the existing output folder changed (None: identical)."""
    v: list[Violation] = _executed()
    text = "\n".join((out.stdout, out.stderr, out.fd_output))
    if out.status == "timeout":
        v.append(Violation("hang", f"the build took more than {BUILD_TIMEOUT} s {out.detail}", "timeout"))
    elif out.status == "crashed":
        v.append(Violation("crash", out.detail, out.detail))
    elif out.status == "raised":
        v.append(
            Violation(
                "exception",
                f"{out.exc_type}: {out.exc_message[:500]}\n{out.traceback[-3000:]}",
                f"{out.exc_type} at {out.where_modelgen or out.where}",
            )
        )
    elif out.value not in (0, 2):
        tail = "\n".join(text.strip().splitlines()[-12:])
        after = text.split("FAILED, previous output kept", 1)[-1].strip().splitlines() if "FAILED" in text else []
        reason = re.sub(r"'[^']*'|\"[^\"]*\"", "'X'", after[0] if after else "")
        reason = re.sub(r"[-+]?\d[\d.e+-]*", "N", reason)[:70]
        v.append(Violation("exit-code", f"exit {out.value!r}:\n{tail}", f"exit {out.value}: {reason}"))
    if changed and not (out.status == "returned" and out.value == 0):
        v.append(Violation("output-changed", changed, "output folder changed"))
    if "Traceback" in text:
        v.append(Violation("traceback", text[-3000:], "Traceback printed"))
    if re.search(r"internal error", text, re.I):
        v.append(Violation("internal-error", text[-2000:], "internal error printed"))
    if out.status == "returned" and out.value == 2:
        lines = [ln for ln in (out.stdout + "\n" + out.stderr + "\n" + out.fd_output).splitlines() if ln.strip()]
        errors = [m.group("msg") for m in map(_ERROR_LINE.match, lines) if m]
        stray = [
            ln for ln in lines if not (_ERROR_LINE.match(ln) or _WARNING_LINE.match(ln) or _SUMMARY_LINE.match(ln))
        ]
        if not errors:
            v.append(Violation("message", f"exit 2 without an 'error: ' line:\n{text[-1500:]}", "no error line"))
        for msg in errors:
            for category, detail in message_problems(msg, files):
                v.append(Violation("message", f"{category} {detail}: {msg[:700]!r}", category))
        if stray:
            v.append(
                Violation(
                    "message",
                    "lines that are not 'error: ...' one-liners: " + repr("\n".join(stray)[:1500]),
                    "stray output lines",
                )
            )
        if not any(_ERROR_LINE.match(ln) for ln in out.stderr.splitlines()):
            v.append(
                Violation(
                    "stderr", f"stderr has no 'error: ' line; stdout was {out.stdout[-800:]!r}", "error not on stderr"
                )
            )
    return v


C_COMPILER = next((c for c in ("cc", "gcc", "clang") if shutil.which(c)), None)


def generated_problems(out_dir: Path, before: dict[str, str], after: dict[str, str]) -> list[Violation]:
    """A build that exits 0 wrote files that parse: every Python file compiles, the manifest is
    JSON and (with a C compiler) every C file passes ``-fsyntax-only`` (names and descriptions
    end up in docstrings, string literals and C comments)."""
    v = []
    for rel in sorted(k for k in after if before.get(k) != after[k]):
        path = out_dir / rel
        try:
            if path.suffix == ".py":
                compile(path.read_bytes(), str(path), "exec", dont_inherit=True)
            elif path.suffix == ".json":
                json.loads(path.read_bytes())
        except (SyntaxError, ValueError) as exc:
            v.append(
                Violation("generated", f"{rel}: {type(exc).__name__}: {exc}", f"generated {path.suffix} does not parse")
            )
        if path.suffix == ".c" and C_COMPILER:
            try:
                res = subprocess.run(
                    [C_COMPILER, "-fsyntax-only", "-std=c99", "-w", path.name],
                    cwd=path.parent,
                    capture_output=True,
                    text=True,
                    timeout=60,
                )
            except subprocess.TimeoutExpired:
                v.append(
                    Violation(
                        "generated", f"{rel}: the C syntax check did not finish", "generated .c hangs the compiler"
                    )
                )
                continue
            if res.returncode:
                v.append(Violation("generated", f"{rel}: {res.stderr[-1500:]}", "generated .c does not compile"))
    return v


def raise_first(violations: list[Violation], case) -> None:
    """Fail with the most severe violation's class, the input and all violations."""
    __tracebackhide__ = True  # the message has it all
    if not violations:
        return
    order = list(KINDS)
    violations = sorted(violations, key=lambda x: order.index(x.kind))
    report = "\n\n".join(f"[{x.kind}] {x.detail}" for x in violations)
    raise KINDS[violations[0].kind](f"{len(violations)} contract violation(s) for this input:\n{case!r}\n\n{report}")


def tree_digest(folder: Path) -> dict[str, str]:
    """sha256 of every file below ``folder`` but ``__pycache__`` and ``*.so``, by relative path."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder)
        if "__pycache__" in rel.parts or p.name.endswith(".so") or not p.is_file():
            continue
        out[rel.as_posix()] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def digest_change(before: dict[str, str], after: dict[str, str]) -> str | None:
    if before == after:
        return None
    added = sorted(set(after) - set(before))
    removed = sorted(set(before) - set(after))
    modified = sorted(k for k in set(before) & set(after) if before[k] != after[k])
    return f"added {added[:8]}, removed {removed[:8]}, modified {modified[:8]}"


# --------------------------------------------------------------------------------------------
# Cases: a spec (bytes) and the files beside it
# --------------------------------------------------------------------------------------------


def show_bytes(data: bytes, limit: int = 4000) -> str:
    """The text of ``data`` when it is plain UTF-8, else a bytes literal per line."""
    try:
        text = data.decode("utf-8")
        if not _unreadable(text.replace("\n", "").replace("\t", "")):
            return text if len(text) <= limit else text[:limit] + f"\n... ({len(text)} characters)"
    except UnicodeDecodeError:
        pass
    shown = "\n".join(repr(line) for line in data.splitlines(keepends=True))
    return shown if len(shown) <= limit else shown[:limit] + f"\n... ({len(data)} bytes)"


@dataclass
class Case:
    base: str
    ops: list[str]
    spec: bytes
    files: dict[str, bytes] = field(default_factory=dict)  # beside the spec, e.g. the URDF
    originals: dict[str, bytes] = field(default_factory=dict)  # unmutated files, for a diff

    def __repr__(self) -> str:
        parts = [f"Case(base={self.base!r}, ops={self.ops!r})", "----- spec.yaml -----", show_bytes(self.spec)]
        for name, data in self.files.items():
            original = self.originals.get(name)
            if original == data:
                parts.append(f"----- {name}: unchanged copy of the base -----")
                continue
            parts.append(f"----- {name} -----")
            try:
                if original is None:
                    raise UnicodeDecodeError("utf-8", b"", 0, 1, "no base")
                diff = "".join(
                    difflib.unified_diff(
                        original.decode().splitlines(True), data.decode().splitlines(True), f"base/{name}", name, n=1
                    )
                )
                parts.append(diff if len(diff) < 4000 else diff[:4000] + "\n...")
            except UnicodeDecodeError:
                parts.append(show_bytes(data))
        return "\n".join(parts)

    def _repr_pretty_(self, p, cycle):  # Hypothesis' "Falsifying example": the full text is in the error
        p.text(f"Case(base={self.base!r}, ops={self.ops!r})")

    def write(self, folder: Path) -> Path:
        folder.mkdir(parents=True, exist_ok=True)
        for name, data in self.files.items():
            (folder / name).write_bytes(data)
        spec = folder / "spec.yaml"
        spec.write_bytes(self.spec)
        return spec

    def accepted_files(self, spec: Path) -> dict[str, int]:
        """File names an error may start with, and their line counts."""
        out = {}
        for path, data in [(spec, self.spec)] + [(spec.parent / n, d) for n, d in self.files.items()]:
            n = len(data.decode("utf-8", "replace").splitlines()) + 1  # YAML line breaks include NEL, LS, PS
            for form in (str(path), os.path.relpath(path), path.name):
                out[form] = n
        try:  # the URDF the spec names, wherever it is
            ref = yaml.safe_load(self.spec).get("urdf")
            if isinstance(ref, str) and ref and not ref.startswith("example-robot-data://"):
                urdf = (spec.parent / ref).resolve()
                n = len(urdf.read_bytes().splitlines()) + 1 if urdf.is_file() else 1
                for form in (str(urdf), os.path.relpath(urdf), urdf.name, ref):
                    out[form] = n
        except Exception:
            pass
        for ref in re.findall(rb"example-robot-data://([^\s\"',}]+)", self.spec):
            try:
                from modelgen.spec.urdf import example_robot_data_dir

                urdf = example_robot_data_dir() / ref.decode("utf-8", "replace")
                n = len(urdf.read_bytes().splitlines()) + 1
            except (OSError, ImportError, ValueError):
                continue
            for form in (str(urdf), os.path.relpath(urdf), urdf.name):
                out[form] = n
        return out


# --------------------------------------------------------------------------------------------
# YAML emission with the features plain dumping cannot make: anchors, aliases, tags, merge
# keys, duplicate keys
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Raw:
    """YAML text emitted verbatim (a tagged scalar, an alias, a flow collection ...)."""

    text: str


@dataclass
class Pairs:
    """A mapping that may repeat keys."""

    pairs: list


@dataclass
class Anchored:
    name: str
    value: object


_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_YAML_WORDS = {
    w
    for base in ("y", "n", "yes", "no", "true", "false", "on", "off", "null")
    for w in (base, base.title(), base.upper())
}


def yaml_str(s: str) -> str:
    """``s`` as a YAML scalar that loads back to exactly ``s``."""
    if _PLAIN.match(s) and s not in _YAML_WORDS:
        return s
    out = ['"']
    for ch in s:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif o < 0x20 or 0x7F <= o <= 0xA0 or 0xD800 <= o <= 0xDFFF or o in (0x2028, 0x2029, 0xFEFF, 0xFFFE, 0xFFFF):
            out.append(f"\\u{o:04x}")
        else:
            out.append(ch)
    return "".join(out) + '"'


def yaml_float(x: float) -> str:
    if math.isnan(x):
        return ".nan"
    if math.isinf(x):
        return ".inf" if x > 0 else "-.inf"
    text = repr(x)
    if "e" in text:
        mantissa, exponent = text.split("e")
        text = (mantissa if "." in mantissa else mantissa + ".0") + "e" + exponent
    return text


def _scalar(x) -> str:
    if isinstance(x, Raw):
        return x.text
    if isinstance(x, bool):
        return "true" if x else "false"
    if x is None:
        return "null"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        return yaml_float(x)
    if isinstance(x, str):
        return yaml_str(x)
    raise TypeError(type(x))


def _is_scalar(x) -> bool:
    return not isinstance(x, (dict, list, Pairs, Anchored))


def _key(k) -> str:
    return _scalar(k)


def _node(x, indent: int) -> tuple[str, list[str]]:
    """(inline text after ``key:`` or ``-``, block lines) of ``x`` as a block at ``indent``."""
    pad = " " * indent
    if isinstance(x, Anchored):
        head, body = _node(x.value, indent)
        return f" &{x.name}{head}", body
    if isinstance(x, (dict, Pairs)):
        items = list(x.items()) if isinstance(x, dict) else list(x.pairs)
        if not items:
            return " {}", []
        if (
            isinstance(x, dict)
            and len(items) <= 6
            and all(_is_scalar(v) and not isinstance(v, Raw) for _, v in items)
            and all(isinstance(k, str) for k, _ in items)
        ):
            return " {" + ", ".join(f"{_key(k)}: {_scalar(v)}" for k, v in items) + "}", []
        lines = []
        for k, v in items:
            head, body = _node(v, indent + 2)
            lines.append(f"{pad}{_key(k)}:{head}")
            lines += body
        return "", lines
    if isinstance(x, list):
        if not x:
            return " []", []
        if all(_is_scalar(v) for v in x):
            return " [" + ", ".join(_scalar(v) for v in x) + "]", []
        lines = []
        for v in x:
            head, body = _node(v, indent + 2)
            if not head and body:
                lines.append(pad + "- " + body[0][indent + 2 :])
                lines += body[1:]
            else:
                lines.append(f"{pad}-{head}")
                lines += body
        return "", lines
    return " " + _scalar(x), []


def to_yaml(doc) -> str:
    head, body = _node(doc, 0)
    return ("\n".join(body) if body else head.strip()) + "\n"


# --------------------------------------------------------------------------------------------
# Valid bases
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Base:
    name: str
    text: str  # the YAML spec
    files: tuple = ()  # ((file name, bytes), ...) copied beside the spec

    @property
    def is_urdf(self) -> bool:
        return "urdf:" in self.text


def _finger_edu_urdf() -> bytes | None:
    try:
        from modelgen.spec.urdf import example_robot_data_dir

        return (example_robot_data_dir() / "finger_edu_description/robots/finger_edu.urdf").read_bytes()
    except (OSError, ImportError):
        return None


def _bases() -> dict[str, Base]:
    bases = {
        "fuzz_arm": Base("fuzz_arm", (DATA / "fuzz_arm.yaml").read_text()),
        "tiny_arm": Base(
            "tiny_arm",
            (DATA / "tiny_arm.yaml").read_text(),
            (("tiny_arm.urdf", (DATA / "tiny_arm.urdf").read_bytes()),),
        ),
    }
    for name in (
        "seed003_planar_arm",
        "seed000_finger",
        "seed001_elastic_finger",
        "seed004_tendon_finger",
        "finger_edu",
        "ur5",
        "panda",
    ):
        path = ROOT / "specs" / f"{name}.yaml"
        if path.is_file():
            bases[name] = Base(name, path.read_text())
    finger = _finger_edu_urdf()
    if finger is not None:
        bases["finger_edu_copy"] = Base(
            "finger_edu_copy",
            "name: finger_edu_copy\nurdf: finger_edu.urdf\nbase: base_link\ntip: finger_tip_link\n",
            (("finger_edu.urdf", finger),),
        )
    return bases


BASES = _bases()
YAML_BASES = [b for b in BASES.values() if not b.is_urdf]
URDF_BASES = [b for b in BASES.values() if b.files]
ALL_BASES = list(BASES.values())


# --------------------------------------------------------------------------------------------
# Values, formulas and names
# --------------------------------------------------------------------------------------------

SPECIAL_INTS = [0, 1, -1, 2, 2**31, 2**53 + 1, 2**63, 2**64 + 1, -(2**63) - 1, 10**18, 10**400, -(10**400)]
SPECIAL_FLOATS = [
    0.0,
    -0.0,
    5e-324,
    1e-320,
    1e-300,
    1e-13,
    1e300,
    1e308,
    -1e308,
    1.7976931348623157e308,
    math.nan,
    math.inf,
    -math.inf,
]
SPECIAL_STRINGS = [
    "",
    " ",
    "\n",
    "\t",
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "Infinity",
    "1e999",
    "-1e999",
    "1e-999",
    ".nan",
    ".inf",
    "0x10",
    "0o7",
    "0b1",
    "1_000",
    "1,5",
    "1.5.2",
    "\u0663",
    "\uff11",
    "\u00bd",
    "\u00b2",
    "1e",
    "e1",
    "--1",
    "+-1",
    "None",
    "null",
    "True",
    "false",
    "~",
    "[]",
    "{}",
    "[0, 0, 1]",
    "0 0 1",
    "a" * 1000,
    "\x00",
    "\x1b[31mred",
    "\u00e9",
    "\u540d\u524d",
    "\U0001f916",
    "\u202eevil",
    "\ufeff",
    "'",
    '"',
    "\\",
    "{{",
    "%s",
    "${HOME}",
    "$(id)",
    "`id`",
    "*",
    "&",
    "!",
    "|",
    ">",
]
RAW_SCALARS = [
    ".nan",
    ".NaN",
    ".NAN",
    ".inf",
    "-.inf",
    "+.inf",
    ".Inf",
    "~",
    "null",
    "yes",
    "No",
    "on",
    "OFF",
    "y",
    "0x1F",
    "-0x1F",
    "0o17",
    "017",
    "0b101",
    "1_000",
    "1:20",
    "190:20:30.15",
    "6.8523015e+5",
    "1.0e+400",
    "-1.0e+400",
    "2001-12-14",
    "2001-12-14t21:59:43.10-05:00",
    "!!binary aGVsbG8=",
    "!!binary '!!!'",
    "!!set {a, b}",
    "!!omap [a: 1, b: 2]",
    "!!pairs [a: 1]",
    "!!int abc",
    "!!int 1e3",
    "!!float abc",
    "!!float 1e999",
    "!!bool maybe",
    "!!null x",
    "!!str 5",
    "!!timestamp 2001-13-45",
    "!!timestamp yesterday",
    "!!map []",
    "!!seq {}",
    "!!foo 1",
    "!foo bar",
    "!<tag:yaml.org,2002:int> 7",
    "!<!> x",
    f"!!python/object/apply:os.system ['touch {CANARY}']",
    "!!python/name:os.system ''",
    f"!!python/object/apply:pathlib.Path.touch [!!python/object/apply:pathlib.Path ['{CANARY}']]",
    "!!python/tuple [1, 2]",
    "!!python/complex 1+2j",
    "!!merge x",
    "!!value =",
    "'single'",
    '"double \\x41"',
    '"\\ud800"',
    '"a\\udfffb"',
    '"\\U0010FFFF"',
    '"\\0"',
    '"\\e"',
    '"\\N\\_\\L\\P"',
    "=",
    "<<",
    "[1, 2",
    "{a: 1",
    "*undefined_alias",
    "&lonely 1",
    "&a [*a]",
    "1" + "0" * 5000,
    "-" + "9" * 5000,
    "0." + "0" * 400 + "1",
    "1" * 400 + ".0",
]
RESERVED_WORDS = ["sin", "cos", "tan", "sqrt", "pi", "q", "qd", "qdd", "p", "e", "inf", "nan"]
TRICKY_NAMES = [
    '"""',
    "'''",
    'a"""b',
    "a'''b",
    "*/",
    "/*",
    "a*/b",
    "a/*b",
    "\\",
    "a\\b",
    "a\\",
    "\\n",
    "a\nb",
    "a\rb",
    "a\tb",
    "\u00e9",
    "\u00fcn\u00efc\u00f8d\u00e9",
    "\u540d\u524d",
    "\U0001f916",
    "a\u200bb",
    "\u202ename",
    "class",
    "def",
    "None",
    "True",
    "lambda",
    "import",
    "__init__",
    "__main__",
    "__builtins__",
    "__class__",
    "__",
    "a__b",
    "_",
    "_0",
    "0abc",
    "a-b",
    "a_b",
    "a.b",
    "a b",
    "a/b",
    "a:b",
    "a[0]",
    "a=b",
    "a,b",
    "a;b",
    "${x}",
    "%s",
    "{0}",
    "qd_tip",
    "fk_tip",
    "jacobian_tip",
    "dot_tip",
    "dot_qd_tip",
    "_support",
    "_kernels",
    "_c_support",
    "c_backend",
    "example",
    "manifest",
    "M",
    "C",
    "G",
    "tau",
    "q",
    "qd",
    "qdd",
    "p",
    "P0",
    "NQ",
    "NP",
    "NAME",
    "FRAMES",
    "np",
    "_np",
    "_k",
    "_call",
    "_select",
    "math",
    "casadi",
    "ca",
    "sys",
    "os",
    "int",
    "float",
    "double",
    "main",
    "struct",
    "return",
    "void",
    "static",
    "inline",
    "restrict",
    "auto",
    "signed",
    "sin",
    "cos",
    "sqrt",
    "pi",
    "base",
    "tip",
    "world",
    "universe",
    "x" * 300,
    "",
    " ",
    "a\x00b",
    "a\x1bb",
    "CON",
    "nul",
    ".",
    "..",
    "-",
    "--no-c",
    "~",
    "null",
    "yes",
    "1",
    "1.5",
    "1e3",
    "inf",
    "nan",
    "\u0130",
    "\u212a",
    "\ufb01",
]
COLLIDING = [
    ("a-b", "a_b"),
    ("a.b", "a_b"),
    ("a b", "a_b"),
    ("tip", "TIP"),
    ("\u00e9", "e"),
    ("a__b", "a_b"),
    ("x\u00e9", "x_"),
    ("1a", "_1a"),
    ("dot_tip", "tip"),
    ("dot_qd_tip", "tip"),
    ("qd_tip", "tip"),
    ("K", "\u212a"),
    ("fi", "\ufb01"),
]


@functools.cache
def names() -> st.SearchStrategy[str]:
    return st.one_of(
        st.sampled_from(TRICKY_NAMES),
        st.from_regex(r"\A[A-Za-z_][A-Za-z0-9_]{0,12}\Z"),
        st.sampled_from(keyword.kwlist + ["print", "len", "object", "type", "self", "cls"]),
        st.text(max_size=10),
    )


@functools.cache
def valid_names() -> st.SearchStrategy[str]:
    """Names the loader accepts, most of them awkward for generated code."""
    return st.one_of(
        st.sampled_from(
            [n for n in TRICKY_NAMES if n.isidentifier()]
            + [n for n in TRICKY_NAMES if n and not any(c.isspace() for c in n)]
        ),
        st.from_regex(r"\A[A-Za-z_][A-Za-z0-9_]{0,12}\Z"),
    )


SPECIAL_FORMULAS = [
    f"__import__('os').system('touch {CANARY}')",
    f"open('{CANARY}', 'w')",
    f"().__class__.__base__.__subclasses__()[0].__init__.__globals__['__builtins__']['open']('{CANARY}', 'w')",
    f"[c for c in ().__class__.__base__.__subclasses__() if c.__name__ == 'Path'][0]('{CANARY}').touch()",
    f"(lambda: __import__('pathlib').Path('{CANARY}').touch())()",
    "9**9**9",
    "10**10**10",
    "2**100000",
    "(2**64)**(2**64)",
    "1e308*10",
    "-1e308*10",
    "1e308+1e308",
    "1/0",
    "1.0/0.0",
    "0/0",
    "1//0",
    "1%0",
    "0**-1",
    "0.0**-1",
    "sqrt(-1)",
    "(-8)**(1/3)",
    "(-1)**0.5",
    "sqrt(-1)**2",
    "tan(pi/2)",
    "sin(1e308)",
    "1e-400",
    "1e999",
    "-1e999",
    "1" + "0" * 400,
    "1" + "0" * 5000,
    "(" * 100 + "1" + ")" * 100,
    "(" * 1000 + "1" + ")" * 1000,
    "(" * 30 + "1" + ")" * 30,
    "-" * 1000 + "1",
    "+".join(["1"] * 5000),
    "*".join(["1"] * 300),
    "sin(" * 200 + "1" + ")" * 200,
    "sin(" * 20 + "1" + ")" * 20,
    "().__class__.__bases__[0].__subclasses__()",
    "__import__('os').system('echo pwned')",
    "(lambda: 1)()",
    "[x for x in ()]",
    "{}.keys()",
    "__builtins__",
    "globals()",
    "sin(1, 2)",
    "sin()",
    "sin",
    "cos(x=1)",
    "sqrt(sqrt)",
    "pi()",
    "pi.real",
    "(1).real",
    "1 if 1 else 0",
    "not 1",
    "1 < 2",
    "~1",
    "1 and 2",
    "1 @ 2",
    "1 << 64",
    "f'{1}'",
    "b'x'",
    "'x'",
    "1j",
    "...",
    "None",
    "True",
    "x[0]",
    "(z := 1)",
    "*a",
    "yield 1",
    "await x",
    "1;2",
    "import os",
    "#c",
    "1 #c",
    "",
    " ",
    "\t1",
    "1\n+1",
    "\\x00",
    "\x00",
    "1\x00",
    "\u00b2",
    "\uff11",
    "\U0001d459",
    "1e",
    "1..2",
    "0x10",
    "0o7",
    "0b1",
    "1_0",
    "sin(pi)**2+cos(pi)**2",
    "e",
    "exp(1)",
    "abs(-1)",
    "log(2)",
    "max(1, 2)",
    "eval('1')",
    "exec('1')",
    "open('/etc/passwd')",
    "print(1)",
    "getattr(1, 'real')",
]


def formulas(params) -> st.SearchStrategy[str]:
    """Random arithmetic over ``params``, and formulas made to hurt."""
    return _formulas(tuple(params))


@functools.cache
def _formulas(params: tuple) -> st.SearchStrategy[str]:
    names_ = list(params) or ["x"]
    leaf = st.one_of(
        st.sampled_from(names_),
        st.sampled_from(names_),
        st.integers(0, 100).map(str),
        st.floats(0, 10, allow_nan=False).map(repr),
        st.sampled_from(
            [
                "0",
                "1",
                "2",
                "0.5",
                "1e308",
                "1e-308",
                "9",
                "pi",
                "sin",
                "cos",
                "sqrt",
                "tan",
                "__import__",
                "__class__",
                "l9",
                "q",
                "tau",
                "np",
                "1e999",
                "1j",
                "'a'",
                "None",
            ]
        ),
    )

    def grow(sub):
        return st.one_of(
            st.tuples(
                sub,
                st.sampled_from(
                    ["+", "-", "*", "/", "**", "+", "*", "/", "**", "%", "//", "@", "<", " and ", " if 1 else "]
                ),
                sub,
                st.booleans(),
            ).map(lambda t: f"({t[0]}{t[1]}{t[2]})" if t[3] else f"{t[0]}{t[1]}{t[2]}"),
            st.tuples(st.sampled_from(["-", "+", "-", "~", "not "]), sub).map("".join),
            st.tuples(
                st.sampled_from(["sin", "cos", "sqrt", "tan", "sin", "sqrt", "abs", "exp", "__import__"]),
                st.lists(sub, min_size=1, max_size=3),
                st.integers(0, 9),
            ).map(lambda t: f"{t[0]}({', '.join(t[1])})" if t[2] else f"{t[0]}({t[1][0] if t[1] else ''}, x=1)"),
            sub.map(lambda s: f"({s})"),
            st.tuples(sub, st.sampled_from([".real", ".__class__", "[0]", "()", ".__dict__"])).map("".join),
            sub.map(lambda s: f"(lambda: {s})()"),
            sub.map(lambda s: f"[{s} for _ in (1,)][0]"),
        )

    specials = st.sampled_from(
        SPECIAL_FORMULAS
        + [
            f"{names_[0]}/({names_[0]}-{names_[0]})",
            f"sqrt(-{names_[0]})",
            f"{names_[0]}**{names_[0]}**99",
            f"1/(sin({names_[0]})-sin({names_[0]}))",
            f"{names_[0]}**-1000",
            "*".join(names_ * 20),
            f"({names_[0]}" + "+1" * 300 + ")",
            f"{names_[0]}.real",
            f"{names_[0]}()",
            f"{names_[0]}[0]",
        ]
    )
    return st.one_of(st.recursive(leaf, grow, max_leaves=10), specials)


def weird_values(params) -> st.SearchStrategy:
    return _weird_values(tuple(params))


@functools.cache
def _weird_values(params: tuple) -> st.SearchStrategy:
    scalars = st.one_of(
        st.integers(-10, 10),
        st.integers(),
        st.sampled_from(SPECIAL_INTS),
        st.floats(),
        st.sampled_from(SPECIAL_FLOATS),
        st.booleans(),
        st.none(),
        st.sampled_from(SPECIAL_STRINGS),
        st.text(max_size=20),
        st.sampled_from(RAW_SCALARS).map(Raw),
        formulas(params),
        names(),
    )
    return st.recursive(
        scalars,
        lambda sub: st.one_of(st.lists(sub, max_size=4), st.dictionaries(st.text(max_size=6), sub, max_size=3)),
        max_leaves=6,
    )


def equivalent_formula(draw, value, params: list[str]) -> str:
    """A formula with the same value as the number or formula ``value``."""
    text = repr(float(value)) if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)
    p = draw(st.sampled_from(params)) if params else "1"
    forms = [
        f"({text})",
        f"{text}*1",
        f"1*({text})",
        f"({text})/1",
        f"+({text})",
        f"-(-({text}))",
        f"({text})+0*{p}",
        f"({text})*({p}/{p})",
        f"({text})**1",
        f"sin(0)+({text})",
        f"(sin({p})**2+cos({p})**2)*({text})",
        f"({text})+{p}-{p}",
        f"2*({text})/2",
        f"(({text}))",
        f"{text} + 0.0",
        f"sqrt(({text})**2)*1" if not text.startswith("-") else f"({text})",
    ]
    return draw(st.sampled_from(forms))


# --------------------------------------------------------------------------------------------
# Navigating and editing parsed YAML data
# --------------------------------------------------------------------------------------------


def walk(obj, path=()):
    yield path, obj
    if isinstance(obj, dict):
        for k, v in list(obj.items()):
            yield from walk(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from walk(v, path + (i,))


def paths(root, include_root=False) -> list[tuple]:
    return [p for p, _ in walk(root) if p or include_root]


def get(root, path):
    for k in path:
        root = root[k]
    return root


def put(root, path, value):
    get(root, path[:-1])[path[-1]] = value


def remove(root, path):
    parent = get(root, path[:-1])
    if isinstance(parent, dict):
        del parent[path[-1]]
    else:
        parent.pop(path[-1])


def show_path(path) -> str:
    out = ""
    for k in path:
        out += f"[{k}]" if isinstance(k, int) else (f".{k}" if out else str(k))
    return out or "<root>"


def short(x, n=80) -> str:
    text = repr(x)
    return text if len(text) <= n else text[: n - 3] + "..."


NAME_KEYS = {
    "name",
    "type",
    "parent",
    "child",
    "joint",
    "master",
    "base",
    "tip",
    "urdf",
    "description",
    "motors",
    "kinematic_parameters",
}
NUMBER_ONLY = {"axis", "matrix", "ratio", "offset", "parameters", "parameter_sets"}


def value_positions(root) -> list[tuple]:
    """Leaves that take a number or a formula (r.value)."""
    out = []
    for p, v in walk(root):
        if (
            not p
            or isinstance(v, (dict, list))
            or any(k in NAME_KEYS or k in NUMBER_ONLY for k in p if isinstance(k, str))
        ):
            continue
        if "actuation" in p and "friction" not in p:
            continue
        if isinstance(v, (int, float, str)) and not isinstance(v, bool):
            out.append(p)
    return out


def joints_of(root) -> list[dict]:
    js = root.get("joints") if isinstance(root, dict) else None
    return [j for j in js if isinstance(j, dict) and isinstance(j.get("name"), str)] if isinstance(js, list) else []


def normalize_links(root) -> None:
    """Make every joint's parent and child explicit (the same spec, every link named)."""
    base = root.get("base", "base") if isinstance(root, dict) else "base"
    previous = base
    for j in joints_of(root):
        j.setdefault("parent", previous)
        j.setdefault("child", f"{j['name']}_link")
        previous = j["child"]


def params_of(root) -> list[str]:
    ps = root.get("parameters") if isinstance(root, dict) else None
    return [k for k in ps if isinstance(k, str)] if isinstance(ps, dict) else []


def _sub_name(text: str, old: str, new: str) -> str:
    return re.sub(rf"(?<![A-Za-z0-9_]){re.escape(old)}(?![A-Za-z0-9_])", lambda m: new, text)


def rename(root, kind: str, old: str, new: str) -> None:
    """Rename one entity of ``kind`` everywhere it is referenced."""
    if kind == "model":
        root["name"] = new
    elif kind == "parameter":
        root["parameters"] = {(new if k == old else k): v for k, v in root["parameters"].items()}
        for sets in [root.get("parameter_sets")] if isinstance(root.get("parameter_sets"), dict) else []:
            for s in sets.values():
                if isinstance(s, dict) and old in s:
                    sets_items = {(new if k == old else k): v for k, v in s.items()}
                    s.clear()
                    s.update(sets_items)
        if isinstance(root.get("kinematic_parameters"), list):
            root["kinematic_parameters"] = [new if k == old else k for k in root["kinematic_parameters"]]
        for p, v in list(walk(root)):
            if p and isinstance(v, str) and not any(k in NAME_KEYS for k in p if isinstance(k, str)):
                put(root, p, _sub_name(v, old, new))
    elif kind == "joint":
        for j in joints_of(root):
            if j["name"] == old:
                j["name"] = new
        for c in root.get("couplings", []) if isinstance(root.get("couplings"), list) else []:
            for k in ("joint", "master"):
                if isinstance(c, dict) and c.get(k) == old:
                    c[k] = new
        act = root.get("actuation")
        if isinstance(act, dict) and isinstance(act.get("joints"), list):
            act["joints"] = [new if j == old else j for j in act["joints"]]
    elif kind == "link":
        if root.get("base", "base") == old:
            root["base"] = new
        for j in joints_of(root):
            for k in ("parent", "child"):
                if j.get(k) == old:
                    j[k] = new
        for f in root.get("frames", []) if isinstance(root.get("frames"), list) else []:
            if isinstance(f, dict) and f.get("parent") == old:
                f["parent"] = new
        if root.get("tip") == old:
            root["tip"] = new
    elif kind == "frame":
        for f in root.get("frames", []):
            if isinstance(f, dict) and f.get("name") == old:
                f["name"] = new
    elif kind == "motor":
        act = root["actuation"]
        act["motors"] = [new if m == old else m for m in act["motors"]]
    elif kind == "parameter_set":
        root["parameter_sets"] = {(new if k == old else k): v for k, v in root["parameter_sets"].items()}


def entities(root) -> dict[str, list[str]]:
    if not isinstance(root, dict):
        return {}
    out = {
        "model": [root["name"]] if isinstance(root.get("name"), str) else [],
        "parameter": params_of(root),
        "joint": [j["name"] for j in joints_of(root)],
    }
    if not root.get("urdf"):
        normalize_links(root)
        out["link"] = list(
            dict.fromkeys(
                [root.get("base", "base")] + [j["child"] for j in joints_of(root) if isinstance(j.get("child"), str)]
            )
        )
    frames = root.get("frames")
    out["frame"] = (
        [f["name"] for f in frames if isinstance(f, dict) and isinstance(f.get("name"), str)]
        if isinstance(frames, list)
        else []
    )
    act = root.get("actuation")
    if isinstance(act, dict) and isinstance(act.get("joints"), list):
        act.setdefault("motors", [f"motor{k + 1}" for k in range(len(act["joints"]))])
        out["motor"] = [m for m in act["motors"] if isinstance(m, str)] if isinstance(act["motors"], list) else []
    sets = root.get("parameter_sets")
    out["parameter_set"] = [k for k in sets if isinstance(k, str)] if isinstance(sets, dict) else []
    if root.get("urdf"):
        out.pop("joint")  # URDF joints live in the URDF
    return {k: v for k, v in out.items() if v}


def links_of(root) -> list[str]:
    if not isinstance(root, dict):
        return ["base"]
    if root.get("urdf"):
        return [x for x in (root.get("base"), root.get("tip")) if isinstance(x, str)] or ["base_link"]
    normalize_links(root)
    return [root.get("base", "base")] + [j["child"] for j in joints_of(root)]


# --------------------------------------------------------------------------------------------
# Mutations of the parsed spec. Each takes (draw, root, ctx) and returns (root, description).
# --------------------------------------------------------------------------------------------


@dataclass
class Ctx:
    base: Base
    params: list[str]
    anchors: int = 0

    def anchor(self) -> str:
        self.anchors += 1
        return f"a{self.anchors}"


def op_replace(draw, root, ctx):
    ps = paths(root)
    if not ps:
        return root, "replace: nothing"
    p = draw(st.sampled_from(ps))
    new = draw(weird_values(ctx.params))
    put(root, p, new)
    return root, f"{show_path(p)} = {short(new)}"


def op_delete(draw, root, ctx):
    ps = paths(root)
    if not ps:
        return root, "delete: nothing"
    p = draw(st.sampled_from(ps))
    remove(root, p)
    return root, f"delete {show_path(p)}"


KNOWN_KEYS = [
    "name",
    "description",
    "parameters",
    "parameter_sets",
    "gravity",
    "base",
    "joints",
    "frames",
    "couplings",
    "actuation",
    "kinematic_parameters",
    "urdf",
    "tip",
    "type",
    "parent",
    "child",
    "origin",
    "axis",
    "inertial",
    "friction",
    "transmission",
    "armature",
    "mass",
    "com",
    "inertia",
    "ixx",
    "xyz",
    "rpy",
    "joint",
    "master",
    "ratio",
    "offset",
    "matrix",
    "motors",
    "stiffness",
    "viscous",
]


def _typo(draw, word: str) -> str:
    if not word:
        return "x"
    i = draw(st.integers(0, len(word) - 1))
    how = draw(st.sampled_from(["drop", "double", "swap", "upper", "space", "dash"]))
    if how == "drop":
        return word[:i] + word[i + 1 :] or "x"
    if how == "double":
        return word[:i] + word[i] + word[i:]
    if how == "swap" and i + 1 < len(word):
        return word[:i] + word[i + 1] + word[i] + word[i + 2 :]
    if how == "upper":
        return word.upper()
    if how == "space":
        return word + " "
    return word.replace("_", "-") if "_" in word else word + "-"


def op_unknown_key(draw, root, ctx):
    ds = [p for p, v in walk(root) if isinstance(v, dict)]
    if not ds:
        return root, "unknown key: nothing"
    p = draw(st.sampled_from(ds))
    d = get(root, p)
    existing = [k for k in d if isinstance(k, str)] or ["x"]
    key = draw(
        st.one_of(
            st.sampled_from(KNOWN_KEYS),
            st.sampled_from(existing),
            names(),
            st.sampled_from(["", "a.b", "x[0]", "__proto__", "<<", "joints[0]", ".", "[0]"]),
        )
    )
    if isinstance(key, str) and key in d:
        key = _typo(draw, key)
    if key in d:
        return root, "unknown key: collision"
    value = draw(st.one_of(weird_values(ctx.params), st.sampled_from(list(d.values()) or [1])))
    d[key] = value
    return root, f"{show_path(p)}: add key {key!r} = {short(value)}"


def op_duplicate_key(draw, root, ctx):
    ds = [p for p, v in walk(root) if isinstance(v, dict) and v]
    if not ds:
        return root, "duplicate key: nothing"
    p = draw(st.sampled_from(ds))
    d = get(root, p)
    items = list(d.items())
    i = draw(st.integers(0, len(items) - 1))
    key, value = items[i]
    if draw(st.booleans()):
        value = draw(weird_values(ctx.params))
    j = draw(st.integers(0, len(items)))
    items.insert(j, (key, value))
    new = Pairs(items)
    if p:
        put(root, p, new)
        return root, f"{show_path(p)}: duplicate key {key!r}"
    return new, f"<root>: duplicate key {key!r}"


def op_wrap(draw, root, ctx):
    ps = paths(root)
    if not ps:
        return root, "wrap: nothing"
    p = draw(st.sampled_from(ps))
    v = get(root, p)
    how = draw(st.sampled_from(["list", "dict", "str", "nested"]))
    new = {
        "list": lambda: [v],
        "dict": lambda: {"value": v},
        "nested": lambda: [[v]],
        "str": lambda: str(v) if _is_scalar(v) else json.dumps(v, default=str),
    }[how]()
    put(root, p, new)
    return root, f"{show_path(p)}: wrap as {how}"


def op_swap(draw, root, ctx):
    ps = paths(root)
    if len(ps) < 2:
        return root, "swap: nothing"
    a, b = draw(st.sampled_from(ps)), draw(st.sampled_from(ps))
    if a[: len(b)] == b or b[: len(a)] == a:
        return root, "swap: overlapping"
    va, vb = get(root, a), get(root, b)
    put(root, a, vb)
    put(root, b, va)
    return root, f"swap {show_path(a)} and {show_path(b)}"


def op_formula(draw, root, ctx):
    ps = value_positions(root) if draw(st.integers(0, 4)) else paths(root)
    if not ps:
        return root, "formula: nothing"
    p = draw(st.sampled_from(ps))
    f = draw(formulas(ctx.params))
    put(root, p, f)
    return root, f"{show_path(p)} = formula {short(f)}"


def op_equivalent(draw, root, ctx):
    ps = value_positions(root)
    if not ps:
        return root, "equivalent: nothing"
    p = draw(st.sampled_from(ps))
    f = equivalent_formula(draw, get(root, p), ctx.params)
    put(root, p, f)
    return root, f"{show_path(p)} = same value as {short(f)}"


def op_rename(draw, root, ctx, valid=False):
    ents = entities(root)
    if not ents:
        return root, "rename: nothing"
    kind = draw(st.sampled_from(sorted(ents)))
    old = draw(st.sampled_from(ents[kind]))
    new = draw(valid_names() if valid else names())
    if kind == "parameter" and not (isinstance(new, str) and new.isidentifier()) and draw(st.booleans()):
        new = draw(st.sampled_from([n for n in TRICKY_NAMES if n.isidentifier()]))
    rename(root, kind, old, new)
    ctx.params = params_of(root)
    return root, f"rename {kind} {old!r} -> {new!r}"


def op_collide(draw, root, ctx):
    """Two entities whose names collide once non-word characters become '_' (or by case/NFKC)."""
    a, b = draw(st.sampled_from(COLLIDING))
    ents = entities(root)
    kinds = [k for k, v in ents.items() if len(v) >= 2 and k != "model"] + ["frame"]
    kind = draw(st.sampled_from(kinds))
    if kind == "frame" and len(ents.get("frame", [])) < 2:
        link = draw(st.sampled_from(links_of(root)))
        if not isinstance(root.get("frames"), list):
            root["frames"] = []
        root["frames"] += [{"name": a, "parent": link}, {"name": b, "parent": link}]
        return root, f"add frames {a!r} and {b!r} on {link!r}"
    x, y = ents[kind][0], ents[kind][1]
    rename(root, kind, x, a)
    rename(root, kind, y, b)
    ctx.params = params_of(root)
    return root, f"rename {kind}s {x!r} -> {a!r} and {y!r} -> {b!r}"


def op_add_frames(draw, root, ctx):
    if not isinstance(root, dict):
        return root, "frames: nothing"
    links = links_of(root)
    n = draw(st.integers(1, 3))
    new = []
    for _ in range(n):
        parent = draw(st.one_of(st.sampled_from(links), names()))
        frame = {"name": draw(names()), "parent": parent}
        if draw(st.booleans()):
            frame["xyz"] = [draw(st.one_of(st.floats(-1, 1), formulas(ctx.params))) for _ in range(3)]
        if draw(st.booleans()):
            frame["rpy"] = [draw(st.sampled_from([0, 0.5, "pi/2", "-pi", 1e6, "pi*1e10"])) for _ in range(3)]
        new.append(frame)
    if not isinstance(root.get("frames"), list):
        root["frames"] = []
    root["frames"] += new
    return root, f"add frames {short(new, 300)}"


TEXTS = [
    '"""',
    "'''",
    'a """ b',
    "\\",
    "a\\",
    "*/",
    "/*",
    "*/ int x; /*",
    "\\N{x}",
    "\\u",
    "{",
    "}",
    "%s",
    "%d",
    "\x00",
    "\n\nb",
    "\r",
    "\x1b[2J",
    "\u202e",
    "\ufeff",
    "#",
    "# comment",
    "??/",
    "\\\n",
    "\u00e9\u540d\U0001f916",
    "x" * 5000,
    '"',
    "'",
    "' + '",
    '" + "',
    "${x}",
    "\t",
]


def op_text_fields(draw, root, ctx):
    """Free text that ends up in docstrings and comments: the description."""
    if not isinstance(root, dict):
        return root, "text: nothing"
    text = draw(st.one_of(st.sampled_from(TEXTS), st.text(max_size=30)))
    if draw(st.integers(0, 3)):
        root["description"] = text
    else:
        root["description"] = draw(st.sampled_from(TEXTS)) + text + draw(st.sampled_from(TEXTS))
    return root, f"description = {short(root['description'])}"


def op_structure(draw, root, ctx):
    if not isinstance(root, dict):
        return root, "structure: nothing"
    return draw(st.sampled_from(STRUCTURE_OPS))(draw, root, ctx)


def op_alias(draw, root, ctx):
    """Anchor one node and alias it elsewhere (sometimes before the anchor: undefined alias)."""
    ps = paths(root)
    if len(ps) < 2:
        return root, "alias: nothing"
    i = draw(st.integers(0, len(ps) - 2))
    j = draw(st.integers(i + 1, len(ps) - 1))
    a, b = ps[i], ps[j]
    if b[: len(a)] == a:
        return root, "alias: nested"
    name = ctx.anchor()
    if draw(st.integers(0, 5)) == 0:
        a, b = b, a  # alias first, anchor later
    put(root, a, Anchored(name, get(root, a)))
    put(root, b, Raw(f"*{name}"))
    return root, f"{show_path(b)} = alias of {show_path(a)}"


def op_merge(draw, root, ctx):
    """``<<: *x`` merge keys, from a mapping earlier in the document (or a non-mapping)."""
    ds = [p for p, v in walk(root) if isinstance(v, dict) and p]
    if len(ds) < 2:
        return root, "merge: nothing"
    i = draw(st.integers(0, len(ds) - 2))
    j = draw(st.integers(i + 1, len(ds) - 1))
    src, dst = ds[i], ds[j]
    if dst[: len(src)] == src or src[: len(dst)] == dst:
        return root, "merge: nested"
    name = ctx.anchor()
    src_value = get(root, src)
    put(root, src, Anchored(name, src_value))
    target = get(root, dst)
    kept = {k: v for k, v in target.items() if draw(st.integers(0, 2))}  # inherit the dropped keys
    how = draw(st.sampled_from(["alias", "alias", "list", "scalar", "inline"]))
    merged = {
        "alias": Raw(f"*{name}"),
        "list": Raw(f"[*{name}, {{extra: 1}}]"),
        "scalar": Raw("5"),
        "inline": Raw("{a: 1}"),
    }[how]
    pairs = [(Raw("<<"), merged)] + list(kept.items())
    if draw(st.integers(0, 3)) == 0:
        pairs.append((Raw("<<"), Raw(f"*{name}")))  # two merge keys
    put(root, dst, Pairs(pairs))
    return root, f"{show_path(dst)} = merge ({how}) of {show_path(src)}, keeping {sorted(map(str, kept))}"


def op_bomb(draw, root, ctx):
    """An alias bomb (width**depth values after expansion), or a recursive alias."""
    ps = paths(root)
    if not ps:
        return root, "bomb: nothing"
    p = draw(st.sampled_from(ps))
    kind = draw(st.sampled_from(["bomb", "bomb", "recursive", "recursive-map", "key"]))
    if kind == "bomb":
        width = draw(st.integers(2, 10))
        depth = draw(st.integers(1, 8))
        while width**depth > 10**7:
            depth -= 1
        levels = [f"&b0 [{', '.join(['x'] * width)}]"]
        for d in range(1, depth + 1):
            levels.append(f"&b{d} [{', '.join([f'*b{d - 1}'] * width)}]")
        raw = Raw("[" + ", ".join(levels) + "]")
        desc = f"alias bomb {width}**{depth}"
    elif kind == "recursive":
        raw, desc = Raw("&r [1, *r]"), "recursive alias (list)"
    elif kind == "recursive-map":
        raw, desc = Raw("&r {a: *r}"), "recursive alias (mapping)"
    else:
        raw, desc = Raw("{&k name: 1, *k : 2}"), "alias as a duplicate key"
    put(root, p, raw)
    return root, f"{show_path(p)} = {desc}"


def op_tag(draw, root, ctx):
    ps = paths(root)
    if not ps:
        return root, "tag: nothing"
    p = draw(st.sampled_from(ps))
    v = get(root, p)
    tag = draw(
        st.sampled_from(
            [
                "!foo",
                "!!str",
                "!!int",
                "!!float",
                "!!bool",
                "!!null",
                "!!binary",
                "!!timestamp",
                "!!set",
                "!!omap",
                "!!map",
                "!!seq",
                "!!python/object:os.system",
                "!<x>",
                "!",
                "!!merge",
                "!!python/object/apply:builtins.print",
                "!e!x",
            ]
        )
    )
    inline = _scalar(v) if _is_scalar(v) else json.dumps(v, default=str)
    put(root, p, Raw(f"{tag} {inline}"))
    return root, f"{show_path(p)}: tag {tag}"


def op_deep(draw, root, ctx):
    ps = paths(root)
    if not ps:
        return root, "deep: nothing"
    p = draw(st.sampled_from(ps))
    depth = draw(st.sampled_from([8, 30, 33, 64, 200, 1000, 5000, 50000]))
    how = draw(st.sampled_from(["list", "map", "block"]))
    if how == "list":
        put(root, p, Raw("[" * depth + "1" + "]" * depth))
    elif how == "map":
        put(root, p, Raw("{a: " * depth + "1" + "}" * depth))
    else:
        depth = min(depth, 200)
        v: object = 1
        for _ in range(depth):
            v = [v, 0] if draw(st.booleans()) else {"k": v}
        put(root, p, v)
    return root, f"{show_path(p)} = nested {depth} deep ({how})"


def op_long(draw, root, ctx):
    ps = paths(root)
    if not ps:
        return root, "long: nothing"
    p = draw(st.sampled_from(ps))
    n = draw(st.sampled_from([600, 5000, 100_000, 300_000]))
    piece = draw(st.sampled_from(["x", "1", "a b ", "\u00e9", "m1+", "[", "\\"]))
    put(root, p, (piece * (n // len(piece) + 1))[:n])
    return root, f"{show_path(p)} = {n} characters of {piece!r}"


def op_root(draw, root, ctx):
    new = draw(st.one_of(weird_values(ctx.params), st.sampled_from([[], {}, "", None, [root], {"spec": root}])))
    return new, f"root = {short(new)}"


# --- structural mutations of hand-written specs ------------------------------------------------


def _joints(draw, root):
    normalize_links(root)
    return joints_of(root)


def s_empty_joints(draw, root, ctx):
    root["joints"] = draw(st.sampled_from([[], None, {}, [{}], "joints"]))
    return root, f"joints = {root['joints']!r}"


def s_only_fixed(draw, root, ctx):
    for j in _joints(draw, root):
        j["type"] = "fixed"
        j.pop("axis", None)
    return root, "every joint fixed"


def s_cycle(draw, root, ctx):
    js = _joints(draw, root)
    if len(js) < 2:
        return root, "cycle: too few joints"
    i = draw(st.integers(0, len(js) - 2))
    k = draw(st.integers(i + 1, len(js) - 1))
    js[i]["parent"] = js[k]["child"]
    return root, f"joints[{i}].parent = {js[k]['child']!r} (cycle)"


def s_link_edit(draw, root, ctx):
    js = _joints(draw, root)
    if not js:
        return root, "link edit: nothing"
    i = draw(st.integers(0, len(js) - 1))
    base = root.get("base", "base")
    how = draw(
        st.sampled_from(
            [
                "self",
                "unknown",
                "child-is-base",
                "duplicate-child",
                "parent-later",
                "branch-base",
                "branch",
                "missing-parent-key",
            ]
        )
    )
    j = js[i]
    if how == "self":
        j["parent"] = j["child"]
    elif how == "unknown":
        j["parent"] = draw(names())
    elif how == "child-is-base":
        j["child"] = base
    elif how == "duplicate-child":
        j["child"] = js[draw(st.integers(0, len(js) - 1))]["child"]
    elif how == "parent-later" and i + 1 < len(js):
        j["parent"] = js[-1]["child"]
    elif how == "branch-base":
        j["parent"] = base
    elif how == "branch":
        j["parent"] = js[draw(st.integers(0, i))]["parent"]
    else:
        j.pop("parent")
    return root, f"joints[{i}]: {how}"


def s_reorder(draw, root, ctx):
    js = root.get("joints")
    if not isinstance(js, list) or len(js) < 2:
        return root, "reorder: nothing"
    normalize_links(root)
    root["joints"] = draw(st.permutations(js))
    return root, "joints reordered"


def s_frames(draw, root, ctx):
    links = links_of(root)
    how = draw(
        st.sampled_from(
            ["unknown-link", "on-base", "named-like-link", "duplicate", "empty", "not-a-list", "missing-parent"]
        )
    )
    frames = root.get("frames") if isinstance(root.get("frames"), list) else []
    if how == "unknown-link":
        frames = frames + [{"name": "f", "parent": draw(names())}]
    elif how == "on-base":
        frames = frames + [{"name": "on_base", "parent": links[0], "xyz": [0.1, 0, 0]}]
    elif how == "named-like-link":
        frames = frames + [{"name": draw(st.sampled_from(links)), "parent": links[-1]}]
    elif how == "duplicate" and frames:
        frames = frames + [dict(frames[0])]
    elif how == "empty":
        frames = []
    elif how == "not-a-list":
        frames = {"name": "tip", "parent": links[-1]}
    else:
        frames = frames + [{"name": "f2"}]
    root["frames"] = frames
    return root, f"frames: {how}"


def s_couplings(draw, root, ctx):
    js = _joints(draw, root)
    moving = [j["name"] for j in js if j.get("type") != "fixed"]
    fixed = [j["name"] for j in js if j.get("type") == "fixed"]
    if not moving:
        return root, "couplings: no moving joint"
    a = draw(st.sampled_from(moving))
    b = draw(st.sampled_from(moving))
    how = draw(
        st.sampled_from(
            [
                "self",
                "fixed",
                "chain",
                "twice",
                "empty",
                "joints-key",
                "ratio",
                "valid",
                "unknown",
                "not-a-list",
                "both",
            ]
        )
    )
    existing = root.get("couplings") if isinstance(root.get("couplings"), list) else []
    if how == "self":
        new = existing + [{"joint": a, "master": a}]
    elif how == "fixed" and fixed:
        new = [{"joint": fixed[0], "master": a}]
    elif how == "chain" and len(moving) >= 3:
        new = [{"joint": moving[2], "master": moving[1]}, {"joint": moving[1], "master": moving[0]}]
    elif how == "twice":
        new = [{"joint": a, "master": b}, {"joint": a, "master": b}]
    elif how == "empty":
        new = []
    elif how == "joints-key":
        new = [{"joints": [], "joint": a, "master": b}]
    elif how == "ratio":
        new = [{"joint": a, "master": b, "ratio": draw(weird_values(ctx.params)), "offset": draw(weird_values([]))}]
    elif how == "unknown":
        new = [{"joint": draw(names()), "master": b}]
    elif how == "not-a-list":
        new = {"joint": a, "master": b}
    elif how == "both" and len(moving) >= 2:
        new = [{"joint": moving[0], "master": moving[1]}, {"joint": moving[1], "master": moving[0]}]
    else:
        new = [{"joint": a, "master": b, "ratio": draw(st.sampled_from([0.5, -1.0, 2.0, 1e-12, 1e12]))}]
    root["couplings"] = new
    act = root.get("actuation")
    if draw(st.booleans()) and isinstance(act, dict):
        del root["actuation"]
    return root, f"couplings: {how} {short(new, 200)}"


def _matrix(draw, rows, cols, entries=None):
    entries = entries or st.one_of(st.integers(-3, 3), st.floats(-10, 10), st.sampled_from(SPECIAL_FLOATS))
    return [[draw(entries) for _ in range(cols)] for _ in range(rows)]


def s_actuation(draw, root, ctx):
    js = _joints(draw, root)
    coupled = (
        {c.get("joint") for c in root.get("couplings", []) if isinstance(c, dict)}
        if isinstance(root.get("couplings"), list)
        else set()
    )
    independent = [j["name"] for j in js if j.get("type") != "fixed" and j["name"] not in coupled]
    every = [j["name"] for j in js]
    if not every:
        return root, "actuation: no joints"
    how = draw(
        st.sampled_from(
            [
                "empty",
                "shape",
                "singular",
                "near-singular",
                "huge",
                "tiny",
                "dup-motor",
                "motor-count",
                "friction-count",
                "twice",
                "coupled-or-fixed",
                "valid",
                "not-a-map",
                "matrix-scalar",
                "unknown-joint",
            ]
        )
    )
    n = len(independent) or 1
    sel = independent[: draw(st.integers(1, n))] if independent else every[:1]
    k = len(sel)
    act = {"joints": sel, "matrix": [[float(r == c) + (0.5 if c == r + 1 else 0) for c in range(k)] for r in range(k)]}
    if how == "empty":
        act = {"joints": [], "matrix": draw(st.sampled_from([[], [[]], None]))}
    elif how == "shape":
        act["matrix"] = _matrix(draw, draw(st.integers(0, 3)), draw(st.integers(0, 3)))
    elif how == "singular" and k >= 1:
        row = [draw(st.integers(-2, 2)) for _ in range(k)]
        act["matrix"] = [[x * (r + 1) for x in row] for r in range(k)]
    elif how == "near-singular":
        act["matrix"] = (
            [[1.0 + (1e-13 if r == c == 0 else 0.0) for c in range(k)] for r in range(k)] if k > 1 else [[1e-13]]
        )
    elif how == "huge":
        act["matrix"] = [[1e308 if r == c else 1e307 for c in range(k)] for r in range(k)]
    elif how == "tiny":
        act["matrix"] = [[5e-324 if r == c else 0.0 for c in range(k)] for r in range(k)]
    elif how == "dup-motor":
        act["motors"] = ["m"] * k
    elif how == "motor-count":
        act["motors"] = [f"m{i}" for i in range(draw(st.integers(0, k + 2)))]
    elif how == "friction-count":
        act["friction"] = [{"viscous": 0.1}] * draw(st.integers(1, k + 2))
    elif how == "twice":
        act["joints"] = [sel[0]] * k
    elif how == "coupled-or-fixed":
        others = [x for x in every if x not in independent] or every
        act["joints"] = [draw(st.sampled_from(others))] + sel[1:]
    elif how == "not-a-map":
        act = sel
    elif how == "matrix-scalar":
        act["matrix"] = draw(st.sampled_from([1, "A", [1, 2], [[1, 2], 3]]))
    elif how == "unknown-joint":
        act["joints"] = [draw(names())] + sel[1:]
    root["actuation"] = act
    return root, f"actuation: {how} {short(act, 200)}"


def s_transmission(draw, root, ctx):
    js = _joints(draw, root)
    if not js:
        return root, "transmission: nothing"
    j = draw(st.sampled_from(js))
    kind = draw(st.sampled_from(["rigid", "elastic", "tendon", "bogus", ["elastic"], None, {"type": "rigid"}]))
    keys = ["stiffness", "motor_inertia", "motor_damping", "pretension", "backlash", "friction"]
    t = {"type": kind}
    for key in draw(st.lists(st.sampled_from(keys), max_size=4, unique=True)):
        t[key] = draw(st.one_of(st.sampled_from([0, -1, 1e-3, 10.0, 1e308]), weird_values(ctx.params)))
    j["transmission"] = t
    return root, f"joint {j['name']!r}: transmission {short(t, 200)}"


def s_physics(draw, root, ctx):
    """Numbers that are well-formed but physically odd."""
    js = _joints(draw, root)
    if not js:
        return root, "physics: nothing"
    j = draw(st.sampled_from(js))
    how = draw(
        st.sampled_from(["axis", "mass", "inertia", "no-inertials", "armature", "friction", "gravity", "origin"])
    )
    if how == "axis":
        j["axis"] = draw(
            st.sampled_from(
                [
                    [0, 0, 0],
                    [1, 1, 0],
                    [1e-7, 0, 1],
                    [1e308, 1e308, 0],
                    [5e-324, 0, 0],
                    [0.6, 0.8, 0],
                    [1, 1e-7, 0],
                    [-1, 0, 0],
                    [Raw(".nan"), 0, 1],
                    [1, 0],
                ]
            )
        )
        if j.get("type") == "fixed":
            j["type"] = "revolute"
    elif how == "mass":
        j.setdefault("inertial", {"inertia": {"ixx": 1e-3, "iyy": 1e-3, "izz": 1e-3}})
        if isinstance(j["inertial"], dict):
            j["inertial"]["mass"] = draw(st.sampled_from([0, -1, 1e-300, 1e300, 1e308, "0*1", "-1*1", 5e-324]))
    elif how == "inertia":
        j.setdefault("inertial", {"mass": 1.0})
        if isinstance(j["inertial"], dict):
            vals = st.sampled_from([0, 1e-3, -1e-3, 1e308, 1e-300, 1.0, "1e308*10", 1e154])
            j["inertial"]["inertia"] = {
                k: draw(vals)
                for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
                if k in ("ixx", "iyy", "izz") or draw(st.booleans())
            }
    elif how == "no-inertials":
        for x in js:
            x.pop("inertial", None)
    elif how == "armature":
        j["armature"] = draw(st.sampled_from([-1, 0, 1e308, 1e-300, "-0.0"]))
    elif how == "friction":
        j["friction"] = {
            k: draw(st.sampled_from([-1, 0, 1e308, "nan", "1/0"]))
            for k in ("viscous", "coulomb", "static")
            if draw(st.booleans())
        }
    elif how == "gravity":
        root["gravity"] = draw(
            st.sampled_from(
                [[0, 0, 0], [0, 0, 1e308], [0, 0], [0, 0, 0, 0], "down", [0, 0, "-9.81*1e307"], [0, "g", 0]]
            )
        )
    else:
        j["origin"] = {
            "xyz": [draw(st.sampled_from([0, 1e6, -1e6, 1e-300, 1e308])) for _ in range(3)],
            "rpy": [draw(st.sampled_from([0, 1e6, "pi", "-pi/2", 1e300])) for _ in range(3)],
        }
    return root, f"joint {j['name']!r}: {how}"


def s_parameters(draw, root, ctx):
    how = draw(
        st.sampled_from(
            [
                "reserved",
                "set-unknown",
                "set-negative",
                "set-formula",
                "set-empty",
                "kin-unknown",
                "kin-dup",
                "kin-string",
                "not-a-map",
                "value-formula",
                "many",
            ]
        )
    )
    ps = params_of(root)
    if how == "reserved":
        root.setdefault("parameters", {})
        if isinstance(root["parameters"], dict):
            root["parameters"][draw(st.sampled_from(RESERVED_WORDS + ["__builtins__", "np", "math"]))] = 1.0
    elif how.startswith("set-"):
        p = draw(st.sampled_from(ps)) if ps else "x"
        value = {
            "set-unknown": {"nope": 1.0},
            "set-negative": {p: -1.0},
            "set-formula": {p: f"{p}*2"},
            "set-empty": {},
        }[how]
        root["parameter_sets"] = {draw(st.sampled_from(["s", "class", "a-b", "", "__init__"])): value}
    elif how == "kin-unknown":
        root["kinematic_parameters"] = [draw(names())]
    elif how == "kin-dup" and ps:
        root["kinematic_parameters"] = [ps[0], ps[0]]
    elif how == "kin-string" and ps:
        root["kinematic_parameters"] = ps[0]
    elif how == "not-a-map":
        root["parameters"] = draw(st.sampled_from([[], ["l1"], "l1", 1, None]))
    elif how == "value-formula" and ps:
        root["parameters"][ps[0]] = draw(formulas(ps))
    elif how == "many":
        root["parameters"] = dict(root.get("parameters") or {}) if isinstance(root.get("parameters"), dict) else {}
        root["parameters"].update({f"extra{i}": float(i) for i in range(draw(st.sampled_from([10, 1000, 20000])))})
    ctx.params = params_of(root)
    return root, f"parameters: {how}"


def s_urdf_spec(draw, root, ctx):
    """tip, base and urdf keys of a URDF spec (also turns a hand-written spec into a URDF one)."""
    key = draw(st.sampled_from(["tip", "base", "urdf"]))
    links = ["base_link", "upper", "lower", "tool", "side", "finger_tip_link", "finger_upper_link", "panda_link0"]
    if key == "urdf":
        value = draw(
            st.one_of(
                st.sampled_from(
                    [
                        "",
                        ".",
                        "/",
                        "/etc/passwd",
                        "/proc/self/status",
                        "/dev/null",
                        "/dev/zero",
                        "example-robot-data://",
                        "example-robot-data://../../../../../../etc/passwd",
                        "example-robot-data://finger_edu_description",
                        "x" * 300,
                        "a/" * 3000,
                        "a\x00b",
                        "tiny_arm.urdf/",
                        "TINY_ARM.URDF",
                        "./tiny_arm.urdf",
                        "~/tiny_arm.urdf",
                        "http://example.com/x.urdf",
                        "file:///etc/passwd",
                        "spec.yaml",
                        "example-robot-data://panda_description/urdf/panda.urdf",
                        "../" * 40 + "etc/passwd",
                    ]
                ),
                weird_values([]),
            )
        )
    else:
        value = draw(st.one_of(st.sampled_from(links), weird_values([]), names()))
    root[key] = value
    return root, f"{key} = {short(value)}"


def s_many(draw, root, ctx):
    """Size: many joints, frames or couplings (the loader must stay fast; load tests only)."""
    js = _joints(draw, root)
    n = draw(st.sampled_from([50, 500, 3000]))
    what = draw(st.sampled_from(["joints", "frames", "couplings", "names"]))
    if what == "joints" and js:
        template = {k: v for k, v in js[-1].items() if k not in ("parent", "child")}
        root["joints"] = js + [dict(template, name=f"extra{i}") for i in range(n)]
    elif what == "frames":
        links = links_of(root)
        root["frames"] = [{"name": f"f{i}", "parent": links[i % len(links)]} for i in range(n)]
    elif what == "couplings" and len(js) >= 2:
        root["couplings"] = [{"joint": js[1]["name"], "master": js[0]["name"]}] * n
    elif js:
        rename(root, "joint", js[0]["name"], "j" * n * 20)
    return root, f"many {what}: {n}"


def s_degenerate(draw, root, ctx):
    """Well-formed but degenerate dynamics: a moving link without mass, or with almost none."""
    js = [j for j in _joints(draw, root) if j.get("type") != "fixed"]
    if not js:
        return root, "degenerate: nothing"
    j = draw(st.sampled_from(js))
    how = draw(st.sampled_from(["no-inertial", "tiny-mass", "tiny-inertia"]))
    if how == "no-inertial":
        j.pop("inertial", None)
    elif isinstance(j.get("inertial"), dict):
        if how == "tiny-mass":
            j["inertial"]["mass"] = 1e-12
        else:
            j["inertial"]["inertia"] = {"ixx": 1e-15, "iyy": 1e-15, "izz": 1e-15}
    return root, f"joint {j['name']!r}: {how}"


STRUCTURE_OPS = [
    s_empty_joints,
    s_only_fixed,
    s_cycle,
    s_link_edit,
    s_link_edit,
    s_reorder,
    s_frames,
    s_couplings,
    s_couplings,
    s_actuation,
    s_actuation,
    s_transmission,
    s_physics,
    s_physics,
    s_parameters,
    s_urdf_spec,
    s_degenerate,
]


# --- byte-level mutations of the text -----------------------------------------------------------

INSERT_BYTES = [
    b"\x00",
    b"\xff",
    b"\xfe",
    b"\xc3(",
    b"\xed\xa0\x80",
    b"\xef\xbb\xbf",
    b"\t",
    b"\x1b[31m",
    b"\x07",
    b"\r",
    b"\r\n",
    b"\xc2\x85",
    "\u2028".encode(),
    b"\x0c",
    b"\x7f",
    b"\xc2\x9b",
    b"\x80",
    b"\xf4\x90\x80\x80",
    b"\xc0\xaf",
    b"&",
    b"*",
    b"!",
    b"%",
    b"@",
    b"`",
    b"|",
    b">",
    b"? ",
    b": ",
    b"- ",
    b"{",
    b"}",
    b"[",
    b"]",
    b"#",
    b"'",
    b'"',
    b"\\",
]
PREFIXES = [
    "%YAML 1.1\n---\n",
    "%YAML 1.2\n---\n",
    "%YAML 2.0\n---\n",
    "%TAG !e! tag:example.com,2000:\n---\n",
    "--- !!map\n",
    "---\n",
    "--- |\n",
    "...\n",
    "%FOO bar\n---\n",
    "# comment\n",
    "\ufeff",
    "\ufeff\ufeff",
    "&root\n",
    "!!seq\n",
]
SUFFIXES = [
    "\n---\nname: second\n",
    "\n...\n",
    "\n...\n---\n",
    "\n: :",
    "\n]",
    "\n&a",
    "\n*undefined",
    "\n? x",
    "\n!",
    "\n@",
    "\n`",
    "\n\t",
    "\nname: dup\n",
    "\n" + " " * 5 + "x: 1\n",
    "\x00",
    "\n# end \xe9",
]


def mutate_bytes(draw, text: str) -> tuple[bytes, str]:
    how = draw(
        st.sampled_from(
            [
                "insert",
                "insert",
                "prefix",
                "suffix",
                "encode",
                "truncate",
                "line",
                "line",
                "newlines",
                "empty",
                "replace-char",
            ]
        )
    )
    data = text.encode("utf-8")
    if how == "insert":
        at = draw(st.integers(0, len(data)))
        piece = draw(st.one_of(st.sampled_from(INSERT_BYTES), st.binary(min_size=1, max_size=4)))
        return data[:at] + piece + data[at:], f"insert {piece!r} at byte {at}"
    if how == "prefix":
        p = draw(st.sampled_from(PREFIXES))
        return p.encode() + data, f"prefix {p!r}"
    if how == "suffix":
        s = draw(st.sampled_from(SUFFIXES))
        return data + s.encode("utf-8", "surrogatepass"), f"suffix {s!r}"
    if how == "encode":
        enc = draw(st.sampled_from(["utf-16", "utf-16-le", "utf-32", "latin-1", "cp1252", "utf-8-sig", "utf-7"]))
        return text.encode(enc, "replace"), f"encoded as {enc}"
    if how == "truncate":
        at = draw(st.integers(0, max(0, len(data) - 1)))
        return data[:at], f"truncated at byte {at}"
    if how == "line":
        lines = text.splitlines(keepends=True)
        if not lines:
            return data, "line: empty"
        i = draw(st.integers(0, len(lines) - 1))
        op = draw(st.sampled_from(["delete", "duplicate", "swap", "indent", "dedent", "tabs"]))
        line = lines[i]
        if op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, line)
        elif op == "swap" and i + 1 < len(lines):
            lines[i], lines[i + 1] = lines[i + 1], lines[i]
        elif op == "indent":
            lines[i] = " " * draw(st.integers(1, 3)) + line
        elif op == "dedent":
            lines[i] = line[draw(st.integers(1, 3)) :] if line.startswith(" ") else line
        else:
            lines[i] = line.replace("  ", "\t")
        return "".join(lines).encode("utf-8"), f"line {i + 1}: {op}"
    if how == "newlines":
        nl = draw(st.sampled_from(["\r\n", "\r", "\u2028", "\x85"]))
        return text.replace("\n", nl).encode("utf-8"), f"line ends {nl!r}"
    if how == "empty":
        e = draw(
            st.sampled_from(
                [
                    b"",
                    b"\n",
                    b" ",
                    b"---",
                    b"---\n...\n",
                    b"# only a comment\n",
                    b"~",
                    b"null",
                    b"[]",
                    b"{}",
                    b"\xef\xbb\xbf",
                    b"\x00",
                ]
            )
        )
        return e, f"whole file {e!r}"
    at = draw(st.integers(0, max(0, len(text) - 1)))
    ch = draw(st.sampled_from(["\x00", "\x1b", "\u202e", "\ufeff", "\ufffe", "\x85", "\u00a0", "\t", ":", "#", "-"]))
    return (text[:at] + ch + text[at + 1 :]).encode("utf-8", "surrogatepass"), f"character {at} -> {ch!r}"


# --- URDF mutations --------------------------------------------------------------------------

URDF_ATTR_VALUES = [
    "",
    " ",
    "abc",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e400",
    "-1e400",
    "1e-400",
    "1",
    "0",
    "-1",
    "-0.5",
    "1 2",
    "1 2 3 4",
    "1,2,3",
    "1  2  3",
    "\t1\n2 3",
    "0x1",
    "1_0",
    "\u00bd",
    "\uff11 \uff12 \uff13",
    "1e308 1e308 1e308",
    "0 0 0",
    "nan nan nan",
    "inf 0 0",
    "1 2 three",
    "None",
    "[1,2,3]",
    "-",
    "+",
    ".",
    "1.2.3",
    "1e",
    "1e308",
    "-1e308",
    "5e-324",
    "0 0 1e-7",
    "1 1 1",
]
NUMERIC_ATTRS = {
    "xyz",
    "rpy",
    "value",
    "ixx",
    "iyy",
    "izz",
    "ixy",
    "ixz",
    "iyz",
    "damping",
    "friction",
    "lower",
    "upper",
    "effort",
    "velocity",
    "multiplier",
    "offset",
}


def _element(draw, root, tags=None):
    els = [el for el in root.iter() if tags is None or el.tag in tags]
    return draw(st.sampled_from(els)) if els else None


def _parent_map(root):
    return {c: p for p in root.iter() for c in p}


def mutate_urdf_tree(draw, root, spec) -> str:
    """Mutate the parsed URDF in place; ``spec`` (parsed YAML) may be edited to match."""
    how = draw(
        st.sampled_from(
            [
                "attr",
                "attr",
                "attr",
                "attr-delete",
                "delete",
                "delete",
                "duplicate",
                "cycle",
                "mimic",
                "type",
                "rename",
                "rename-valid",
                "disconnected",
                "root",
                "inertia",
                "axis",
                "namespace",
                "unknown",
            ]
        )
    )
    links = [el.get("name") for el in root.findall("link")]
    joints = root.findall("joint")
    if how == "attr":
        numeric = [el for el in root.iter() if set(el.attrib) & NUMERIC_ATTRS]
        el = draw(st.sampled_from(numeric)) if numeric and draw(st.integers(0, 3)) else _element(draw, root)
        if el is None or not el.attrib:
            return "attr: nothing"
        attr = draw(st.sampled_from(sorted(el.attrib)))
        value = draw(
            st.one_of(
                st.sampled_from(URDF_ATTR_VALUES),
                st.text(max_size=8),
                st.lists(st.floats(), min_size=0, max_size=5).map(lambda xs: " ".join(map(repr, xs))),
            )
        )
        el.set(attr, value)
        return f"<{el.tag} {attr}={value!r}>"
    if how == "attr-delete":
        el = _element(draw, root)
        if el is None or not el.attrib:
            return "attr-delete: nothing"
        attr = draw(st.sampled_from(sorted(el.attrib)))
        del el.attrib[attr]
        return f"<{el.tag}>: delete attribute {attr}"
    if how == "delete":
        el = _element(
            draw,
            root,
            {"child", "parent", "mass", "inertia", "origin", "axis", "inertial", "link", "joint", "dynamics", "limit"},
        )
        if el is None:
            return "delete: nothing"
        _parent_map(root)[el].remove(el)
        return f"delete <{el.tag} {short(el.attrib, 60)}>"
    if how == "duplicate":
        el = _element(draw, root, {"link", "joint", "child", "parent", "mass", "origin", "inertial", "axis"})
        if el is None:
            return "duplicate: nothing"
        parent = _parent_map(root)[el]
        parent.insert(list(parent).index(el) + 1, ET.fromstring(ET.tostring(el)))
        return f"duplicate <{el.tag} {short(el.attrib, 60)}>"
    if how == "cycle" and joints:
        j = draw(st.sampled_from(joints))
        target = draw(st.sampled_from(links)) if links else "x"
        which = draw(st.sampled_from(["child", "parent"]))
        el = j.find(which)
        if el is None:
            return "cycle: nothing"
        el.set("link", target)
        return f"joint {j.get('name')!r}: {which} = {target!r}"
    if how == "mimic" and joints:
        j = draw(st.sampled_from(joints))
        other = draw(st.sampled_from([x.get("name") for x in joints] + ["nope"]))
        m = ET.SubElement(j, "mimic", {"joint": other})
        for attr in ("multiplier", "offset"):
            if draw(st.booleans()):
                m.set(attr, draw(st.sampled_from(["2", "-1", "0", "0.5", "abc", "nan"])))
        return f"joint {j.get('name')!r}: mimic {other!r} {m.attrib}"
    if how == "type" and joints:
        j = draw(st.sampled_from(joints))
        t = draw(
            st.sampled_from(
                [
                    "floating",
                    "planar",
                    "continuous",
                    "prismatic",
                    "revolute",
                    "fixed",
                    "",
                    "bogus",
                    "REVOLUTE",
                    "spherical",
                ]
            )
        )
        j.set("type", t)
        if t in ("revolute", "prismatic") and j.find("limit") is None and draw(st.booleans()):
            ET.SubElement(j, "limit", {"lower": "-1", "upper": "1", "effort": "1", "velocity": "1"})
        return f"joint {j.get('name')!r}: type {t!r}"
    if how in ("rename", "rename-valid") and links:
        old = draw(st.sampled_from(links))
        new = draw(valid_names() if how == "rename-valid" else names())
        for el in root.iter():
            if (el.tag == "link" and el.get("name") == old) or (
                el.tag in ("parent", "child") and el.get("link") == old
            ):
                el.set("name" if el.tag == "link" else "link", new)
        if how == "rename-valid" and isinstance(spec, dict):
            for key in ("base", "tip"):
                if spec.get(key) == old:
                    spec[key] = new
            for f in spec.get("frames", []) if isinstance(spec.get("frames"), list) else []:
                if isinstance(f, dict) and f.get("parent") == old:
                    f["parent"] = new
        return f"link {old!r} -> {new!r}" + (" (spec too)" if how == "rename-valid" else "")
    if how == "disconnected":
        ET.SubElement(root, "link", {"name": draw(st.sampled_from(["island", links[0] if links else "x"]))})
        return "add a disconnected link"
    if how == "root":
        what = draw(st.sampled_from(["rename", "wrap", "empty"]))
        if what == "rename":
            root.tag = "robots"
        elif what == "wrap":
            inner = ET.SubElement(root, "group")
            for child in list(root)[:-1]:
                root.remove(child)
                inner.append(child)
        else:
            for child in list(root):
                root.remove(child)
        return f"root element: {what}"
    if how == "inertia":
        el = _element(draw, root, {"inertia", "mass"})
        if el is None:
            return "inertia: nothing"
        if el.tag == "mass":
            el.set("value", draw(st.sampled_from(["-1", "0", "1e-300", "1e300", "-0", "1e308"])))
        else:
            for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
                if draw(st.booleans()):
                    el.set(k, draw(st.sampled_from(["-0.01", "0", "1e308", "1", "1e-300", "10"])))
        return f"<{el.tag} {el.attrib}>"
    if how == "axis" and joints:
        j = draw(st.sampled_from(joints))
        ax = j.find("axis")
        if ax is None:
            ax = ET.SubElement(j, "axis")
        value = draw(
            st.sampled_from(
                ["0 0 0", "1 1 0", "1e-300 0 0", "1e308 1e308 0", "0 0 -1", "nan 0 0", "1 0", "0.6 0.8 0", "1e200 0 0"]
            )
        )
        ax.set("xyz", value)
        return f"joint {j.get('name')!r}: axis {value!r}"
    if how == "namespace":
        root.set("xmlns", "http://example.com/urdf")
        return "default namespace on <robot>"
    el = _element(draw, root)
    ET.SubElement(
        el,
        draw(st.sampled_from(["gazebo", "transmission", "foo", "link", "joint", "inertial", "mass"])),
        {"name": "extra"},
    )
    return f"<{el.tag}>: add an unknown child"


URDF_TEXT_OPS = ["entity", "bomb", "external", "truncate", "corrupt", "bom", "encoding", "nul", "comment", "empty"]


def mutate_urdf_bytes(draw, data: bytes) -> tuple[bytes, str]:
    how = draw(st.sampled_from(URDF_TEXT_OPS))
    text = data.decode("utf-8", "replace")
    head, sep, rest = text.partition("?>")
    if not sep:
        head, rest = "", text
    else:
        head += sep
    if how == "entity":
        m = re.search(r'"(-?\d+\.\d+)"', rest)
        if m:
            rest = rest[: m.start()] + '"&len;"' + rest[m.end() :]
        value = m.group(1) if m else "0.1"
        return (head + f'\n<!DOCTYPE robot [<!ENTITY len "{value}">]>' + rest).encode(), "DOCTYPE entity &len;"
    if how == "bomb":
        width, depth = draw(st.integers(2, 10)), draw(st.integers(1, 6))
        ents = ['<!ENTITY e0 "lol">'] + [f'<!ENTITY e{d} "{f"&e{d - 1};" * width}">' for d in range(1, depth + 1)]
        doc = (
            head
            + "\n<!DOCTYPE robot ["
            + "".join(ents)
            + "]>"
            + rest.replace("<robot ", f'<robot bomb="&e{depth};" ', 1)
        )
        return doc.encode(), f"entity bomb {width}**{depth}"
    if how == "external":
        target = draw(st.sampled_from(["file:///etc/passwd", "/dev/zero", "http://example.com/x", "missing.ent"]))
        doc = (
            head
            + f'\n<!DOCTYPE robot [<!ENTITY ext SYSTEM "{target}">]>'
            + rest.replace("<robot ", '<robot x="&ext;" ', 1)
        )
        return doc.encode(), f"external entity {target}"
    if how == "truncate":
        at = draw(st.integers(0, max(0, len(data) - 1)))
        return data[:at], f"URDF truncated at byte {at}"
    if how == "corrupt":
        at = draw(st.integers(0, max(0, len(data) - 1)))
        b = draw(st.sampled_from([b"\xff", b"\x00", b"<", b"&", b'"', b"\xe9", b"\x80"]))
        return data[:at] + b + data[at + 1 :], f"URDF byte {at} -> {b!r}"
    if how == "bom":
        bom = draw(st.sampled_from([b"\xef\xbb\xbf", b"\xff\xfe", b"\xfe\xff"]))
        return bom + data, f"URDF BOM {bom!r}"
    if how == "encoding":
        enc = draw(st.sampled_from(["UTF-16", "latin-1", "ascii", "bogus"]))
        return re.sub(rb'encoding="[^"]*"', b"", data).replace(
            b'<?xml version="1.0"', f'<?xml version="1.0" encoding="{enc}"'.encode(), 1
        ), f"URDF declares encoding {enc}"
    if how == "nul":
        at = draw(st.integers(0, max(0, len(data) - 1)))
        return data[:at] + b"\x00" + data[at:], f"URDF NUL at byte {at}"
    if how == "comment":
        return data.replace(b"<link ", b"<!-- c --><?pi x?><link ", 1), "URDF comment and processing instruction"
    e = draw(st.sampled_from([b"", b"<robot/>", b"<robot name='x'></robot>", b"<?xml version='1.0'?>", b"not xml"]))
    return e, f"URDF is {e!r}"


# --------------------------------------------------------------------------------------------
# Case strategies
# --------------------------------------------------------------------------------------------

VALUE_OPS = [
    op_replace,
    op_replace,
    op_replace,
    op_delete,
    op_delete,
    op_unknown_key,
    op_duplicate_key,
    op_wrap,
    op_swap,
    op_formula,
    op_formula,
    op_formula,
    op_equivalent,
    op_rename,
    op_rename,
    op_collide,
    op_add_frames,
    op_text_fields,
    op_structure,
    op_structure,
    op_structure,
    op_structure,
]
LOAD_ONLY_OPS = [s_many]  # valid but large: fast to load, slow (by design) to build
SYNTAX_OPS = [
    op_alias,
    op_alias,
    op_merge,
    op_merge,
    op_bomb,
    op_tag,
    op_tag,
    op_deep,
    op_long,
    op_root,
    op_duplicate_key,
]
LIKELY_VALID_OPS = [
    op_text_fields,
    s_degenerate,
    op_equivalent,
    op_equivalent,
    lambda d, r, c: op_rename(d, r, c, valid=True),
    lambda d, r, c: op_rename(d, r, c, valid=True),
    op_add_frames,
    op_collide,
    op_merge,
    op_alias,
]


def _load_base(base: Base):
    root = yaml.safe_load(base.text)
    return root, Ctx(base, params_of(root))


@st.composite
def yaml_cases(draw, bases, ops, text_chance=0, max_ops=3, raw_text_chance=0):
    """A base spec mutated by 1..max_ops of ``ops``, then (sometimes) at the byte level."""
    base = draw(st.sampled_from(bases))
    log = [f"base {base.name}"]
    if raw_text_chance and draw(st.integers(0, 99)) < raw_text_chance:  # bytes of the original text
        data, desc = mutate_bytes(draw, base.text)
        log.append(desc)
    else:
        root, ctx = _load_base(base)
        for _ in range(draw(st.integers(1, max_ops))):
            fn = draw(st.sampled_from(ops))
            try:
                root, desc = fn(draw, root, ctx)
            except (KeyError, IndexError, TypeError, AttributeError) as exc:  # an earlier op broke the shape
                desc = f"{getattr(fn, '__name__', 'op')}: skipped ({type(exc).__name__})"
            log.append(desc)
        text = to_yaml(root)
        if text_chance and draw(st.integers(0, 99)) < text_chance:
            data, desc = mutate_bytes(draw, text)
            log.append(desc)
        else:
            data = text.encode("utf-8", "surrogatepass")
    files = dict(base.files)
    return Case(base.name, log, data, files, dict(base.files))


@functools.cache
def _normalized_urdf(data: bytes) -> bytes:
    return b'<?xml version="1.0"?>\n' + ET.tostring(ET.fromstring(data), encoding="unicode").encode("utf-8")


@st.composite
def urdf_cases(draw, bases, likely_valid=False):
    """A URDF base with its URDF mutated (tree or bytes) and sometimes its spec."""
    base = draw(st.sampled_from(bases))
    name, original = base.files[0]
    original = _normalized_urdf(original)  # as ElementTree writes it, so that a diff shows only the mutation
    spec_root = yaml.safe_load(base.text)
    log = [f"base {base.name}"]
    data = original
    n = draw(st.integers(1, 2))
    for _ in range(n):
        if not likely_valid and draw(st.integers(0, 3)) == 0:
            data, desc = mutate_urdf_bytes(draw, data)
        else:
            try:
                tree = ET.fromstring(data)
            except Exception:
                continue
            if likely_valid:
                desc = _likely_valid_urdf(draw, tree, spec_root)
            else:
                desc = mutate_urdf_tree(draw, tree, spec_root)
            data = b'<?xml version="1.0"?>\n' + ET.tostring(tree, encoding="unicode").encode("utf-8", "surrogatepass")
        log.append(desc)
    if not likely_valid and draw(st.integers(0, 4)) == 0:
        ctx = Ctx(base, [])
        spec_root, desc = draw(
            st.sampled_from(
                [s_urdf_spec, op_add_frames, op_replace, op_unknown_key, s_couplings, s_actuation, op_merge]
            )
        )(draw, spec_root, ctx)
        log.append(desc)
    return Case(base.name, log, to_yaml(spec_root).encode("utf-8", "surrogatepass"), {name: data}, {name: original})


def _likely_valid_urdf(draw, tree, spec_root) -> str:
    """URDF edits that keep a loadable model: names, mimic, types, dynamics, rotated inertial frames."""
    how = draw(st.sampled_from(["rename-link", "rename-joint", "mimic", "type", "dynamics", "inertial-rpy", "spec"]))
    joints = tree.findall("joint")
    if how == "rename-link":
        old = draw(st.sampled_from([el.get("name") for el in tree.findall("link")]))
        new = draw(valid_names())
        for el in tree.iter():
            if (el.tag == "link" and el.get("name") == old) or (
                el.tag in ("parent", "child") and el.get("link") == old
            ):
                el.set("name" if el.tag == "link" else "link", new)
        for key in ("base", "tip"):
            if spec_root.get(key) == old:
                spec_root[key] = new
        return f"link {old!r} -> {new!r} (spec too)"
    if how == "rename-joint":
        j = draw(st.sampled_from(joints))
        new = draw(valid_names())
        old = j.get("name")
        j.set("name", new)
        return f"joint {old!r} -> {new!r}"
    if how == "mimic":
        a, b = draw(st.sampled_from(joints)), draw(st.sampled_from(joints))
        ET.SubElement(a, "mimic", {"joint": b.get("name"), "multiplier": "0.5", "offset": "0.1"})
        return f"joint {a.get('name')!r}: mimic {b.get('name')!r}"
    if how == "type":
        j = draw(st.sampled_from(joints))
        t = draw(st.sampled_from(["continuous", "prismatic", "revolute", "fixed"]))
        j.set("type", t)
        if t != "fixed" and j.find("axis") is None:
            ET.SubElement(j, "axis", {"xyz": "0 1 0"})
        if t in ("revolute", "prismatic") and j.find("limit") is None:
            ET.SubElement(j, "limit", {"lower": "-1", "upper": "1", "effort": "1", "velocity": "1"})
        return f"joint {j.get('name')!r}: type {t!r}"
    if how == "dynamics":
        j = draw(st.sampled_from(joints))
        d = j.find("dynamics")
        if d is None:
            d = ET.SubElement(j, "dynamics")
        d.set("damping", draw(st.sampled_from(["0", "0.5", "1e-9", "100"])))
        d.set("friction", draw(st.sampled_from(["0", "0.2", "1e-9"])))
        return f"joint {j.get('name')!r}: dynamics {d.attrib}"
    if how == "inertial-rpy":
        inertials = tree.findall("link/inertial")
        if not inertials:
            return "inertial-rpy: nothing"
        el = draw(st.sampled_from(inertials))
        o = el.find("origin")
        if o is None:
            o = ET.SubElement(el, "origin")
        o.set("rpy", draw(st.sampled_from(["0.3 -0.2 1.0", "3.14159 0 0", "0 1.5707963 0", "1e3 0 0"])))
        return f"inertial origin rpy {o.get('rpy')}"
    moving = [j.get("name") for j in joints if j.get("type") in ("revolute", "continuous", "prismatic")]
    links = [el.get("name") for el in tree.findall("link")]
    what = draw(st.sampled_from(["frame", "coupling", "actuation"]))
    if what == "frame" or len(moving) < 2:
        frame = {"name": draw(valid_names()), "parent": draw(st.sampled_from(links)), "xyz": [0.01, 0, 0.02]}
        spec_root.setdefault("frames", []).append(frame)
        return f"spec: frame {frame}"
    if what == "coupling":
        spec_root["couplings"] = [
            {"joint": moving[1], "master": moving[0], "ratio": draw(st.sampled_from([0.5, -2.0]))}
        ]
        return f"spec: couplings {spec_root['couplings']}"
    spec_root["actuation"] = {
        "joints": moving[:2],
        "matrix": [[1, 1], [-1, 1]],
        "motors": draw(st.lists(valid_names(), min_size=2, max_size=2)),
    }
    return f"spec: actuation {spec_root['actuation']}"


# --------------------------------------------------------------------------------------------
# Running cases against the contract
# --------------------------------------------------------------------------------------------

_SCRATCH = Path(tempfile.gettempdir())


def load_violations(case: Case, scratch: Path = _SCRATCH) -> tuple[list[Violation], Outcome]:
    folder = Path(tempfile.mkdtemp(prefix="fuzz-load-", dir=scratch))
    try:
        spec = case.write(folder)
        out = _WORKER.load(spec)
        return check_load(out, case.accepted_files(spec)), out
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def build_violations(
    case: Case, existing: Path, verify: bool, scratch: Path = _SCRATCH
) -> tuple[list[Violation], Outcome]:
    """Build ``case`` into a copy of the ``existing`` output folder."""
    folder = Path(tempfile.mkdtemp(prefix="fuzz-build-", dir=scratch))
    try:
        spec = case.write(folder / "in")
        out_dir = folder / "out"
        shutil.copytree(existing, out_dir, symlinks=True)
        before = tree_digest(out_dir)
        args = ["build", str(spec), "--out", str(out_dir), "--no-c"] + ([] if verify else ["--no-verify"])
        out = run_isolated(lambda: main(args), BUILD_TIMEOUT, BUILD_MEMORY)
        after = tree_digest(out_dir)
        violations = check_build(out, case.accepted_files(spec), digest_change(before, after))
        if out.status == "returned" and out.value == 0:
            violations += generated_problems(out_dir, before, after)
        return violations, out
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def build_existing(root: Path, bases: list[Base]) -> Path:
    """One output folder holding a good (verified) build of each base."""
    specs = []
    for b in bases:
        case = Case(b.name, [], b.text.encode(), dict(b.files))
        specs.append(str(case.write(root / "specs" / b.name)))
    out_dir = root / "generated"
    result = run_isolated(lambda: main(["build", *specs, "--out", str(out_dir), "--no-c"]), 240)
    assert result.status == "returned" and result.value == 0, (
        result.summary(),
        result.stdout[-3000:],
        result.stderr[-3000:],
        result.traceback,
    )
    return out_dir


BUILD_BASES = [BASES[n] for n in ("fuzz_arm", "seed003_planar_arm") if n in BASES]
BUILD_URDF_BASES = [BASES[n] for n in ("tiny_arm",) if n in BASES]


@pytest.fixture(scope="module")
def existing_output(tmp_path_factory) -> Path:
    """The existing output folder: every build base built (and verified) once."""
    return build_existing(tmp_path_factory.mktemp("fuzz-existing"), BUILD_BASES + BUILD_URDF_BASES)


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz-scratch")


# --------------------------------------------------------------------------------------------
# The tests
# --------------------------------------------------------------------------------------------


def _note(case: Case, out: Outcome) -> None:
    note(f"outcome: {out.summary()}")


@fuzz_settings(LOADER_EXAMPLES)
@given(case=yaml_cases(ALL_BASES, VALUE_OPS + LOAD_ONLY_OPS, text_chance=10))
def test_load_mutated_values_and_structure(scratch, case):
    """Values of other types, deleted/unknown/duplicate keys, formulas, names, broken trees."""
    violations, out = load_violations(case, scratch)
    _note(case, out)
    raise_first(violations, case)


@fuzz_settings(LOADER_EXAMPLES)
@given(case=yaml_cases(ALL_BASES, SYNTAX_OPS + VALUE_OPS[:4], text_chance=40, max_ops=2, raw_text_chance=35))
def test_load_mutated_yaml_syntax_and_bytes(scratch, case):
    """Anchors, aliases, merge keys, tags, bombs, deep nesting, long strings, bytes, encodings."""
    violations, out = load_violations(case, scratch)
    _note(case, out)
    raise_first(violations, case)


@fuzz_settings(LOADER_EXAMPLES)
@given(case=urdf_cases(URDF_BASES))
def test_load_mutated_urdf(scratch, case):
    """URDF attributes, elements, cycles, mimic, DOCTYPE/ENTITY, truncation, corrupt bytes."""
    violations, out = load_violations(case, scratch)
    _note(case, out)
    raise_first(violations, case)


@fuzz_settings(20)
@given(
    case=st.one_of(
        yaml_cases(BUILD_BASES, LIKELY_VALID_OPS, max_ops=2),
        yaml_cases(BUILD_BASES, VALUE_OPS + SYNTAX_OPS, text_chance=10, max_ops=2),
    )
)
def test_build_mutated_spec(existing_output, scratch, case):
    """`modelgen build --no-c --no-verify` of mutated hand-written specs."""
    violations, out = build_violations(case, existing_output, verify=False, scratch=scratch)
    _note(case, out)
    raise_first(violations, case)


@fuzz_settings(10)
@given(case=st.one_of(urdf_cases(BUILD_URDF_BASES, likely_valid=True), urdf_cases(BUILD_URDF_BASES)))
def test_build_mutated_urdf(existing_output, scratch, case):
    """`modelgen build --no-c --no-verify` of a URDF spec with a mutated URDF."""
    violations, out = build_violations(case, existing_output, verify=False, scratch=scratch)
    _note(case, out)
    raise_first(violations, case)


@fuzz_settings(8)
@given(
    case=st.one_of(
        yaml_cases(BUILD_BASES, LIKELY_VALID_OPS, max_ops=2), urdf_cases(BUILD_URDF_BASES, likely_valid=True)
    )
)
def test_build_mutated_spec_verified(existing_output, scratch, case):
    """`modelgen build --no-c` with the Pinocchio gate on mutations that keep a valid model:
    a valid spec must pass the gate (exit 0) or be rejected (exit 2), never exit 1."""
    violations, out = build_violations(case, existing_output, verify=True, scratch=scratch)
    _note(case, out)
    raise_first(violations, case)


def test_bases_are_valid(existing_output):
    """Every base loads, and the build bases built and verified (the fixture asserts exit 0)."""
    for base in ALL_BASES:
        case = Case(base.name, [], base.text.encode(), dict(base.files))
        violations, out = load_violations(case)
        assert out.status == "returned", (base.name, out.summary())
    assert {p.name for p in existing_output.iterdir() if p.is_dir()} >= {b.name for b in BUILD_BASES} | {"tiny_arm"}


def test_emitter_round_trips():
    """The YAML emitter used by the mutations writes what it was given."""
    for base in ALL_BASES:
        data = yaml.safe_load(base.text)
        assert yaml.safe_load(to_yaml(data)) == data, base.name
    tricky = {
        "a": [1, 2.5, -0.0, 1e-05, 1e300, None, True, "x y", "a\nb", "\u00e9\x00", "yes", "", "\u2028"],
        "b": {"c": [{"d": 1, "e": [1, [2, {"f": "g"}]]}]},
        "h": [],
        "i": {},
    }
    assert yaml.safe_load(to_yaml(tricky)) == tricky
    doc = to_yaml(Pairs([("x", Anchored("a1", {"p": 1, "q": [1, 2]})), (Raw("<<"), Raw("*a1")), ("x", 2)]))
    assert "&a1" in doc and "<<: *a1" in doc and doc.count("\nx:") + doc.startswith("x:") == 2


def test_harness_kills_hangs_and_reports_crashes():
    """The watchdog itself: a hang inside C code that holds the GIL is killed at the deadline, a
    crash and an escaping exception are reported, an executed input is noticed."""
    n = 9
    t0 = time.monotonic()
    hang = run_isolated(lambda: n**n**n, 0.5)
    assert hang.status == "timeout" and time.monotonic() - t0 < 0.5 * WALL_SLACK + 3, hang.summary()
    slow = run_isolated(lambda: sum(range(10**7)), 0.01, slack=1000)  # finishes, but over its CPU budget
    assert slow.status == "timeout" and "of CPU" in slow.detail, slow.summary()
    assert check_build(hang, {}, None)[0].kind == "hang"
    assert run_isolated(lambda: os.kill(os.getpid(), signal.SIGKILL), 10).status == "crashed"
    raised = run_isolated(lambda: {}["x"], 10)
    assert raised.status == "raised" and raised.exc_type == "builtins.KeyError", raised.summary()
    assert [x.kind for x in check_load(raised, {})] == ["exception"]
    assert run_isolated(lambda: CANARY.touch(), 10).status == "returned"
    assert [x.kind for x in check_load(Outcome("returned", "spec"), {})] == ["executed"]
    assert not CANARY.exists()
