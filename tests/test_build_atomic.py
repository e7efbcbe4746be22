"""Atomic and serialized builds (issue #12): a build killed at any point leaves the old or the new
package, never none; a reader never sees the package missing; builds into one folder serialize;
leftovers of killed builds are removed; damaged output is rebuilt; a crashing spec does not stop
the others; a bad --out is a one-line error; generated files get the modes a plain open() gives."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import modelgen.outdir as mb
from modelgen.build import build
from modelgen.cli import main
from modelgen.outdir import KILL_PHASES, out_lock
from modelgen.packages import import_staged

ROOT = Path(__file__).resolve().parents[1]
NAME, NAME_B = "seed003_planar_arm", "arm_b"
TEXT = (ROOT / "specs/seed003_planar_arm.yaml").read_text()
SUPPORT = ("__init__.py",)  # beside the packages; each package holds its own support modules
QUIET = dict(verify=False, compile_c=False, log=lambda m: None)


def _spec(path: Path, r1: str = "0.3", name: str = NAME) -> Path:
    text = TEXT.replace("r1: 0.3", f"r1: {r1}").replace(f"name: {NAME}", f"name: {name}")
    assert text.count(f"r1: {r1}") == 1 and f"name: {name}" in text
    path.write_text(text)
    return path


def _tree(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".so"
    }


def _cmd(spec: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "modelgen", "build", str(spec), "--out", str(out), "--no-c", *extra]


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != mb.KILL_ENV}
    return dict(env, PYTHONUNBUFFERED="1", **extra)


@pytest.fixture(scope="module")
def refs(tmp_path_factory):
    """An old build (r1 = 0.3, plus a second model) and a reference build of the new spec (r1 = 0.35)."""
    d = tmp_path_factory.mktemp("refs")
    old, new, old_b = _spec(d / "old.yaml"), _spec(d / "new.yaml", "0.35"), _spec(d / "b.yaml", name=NAME_B)
    assert not build([old, old_b], d / "old", **QUIET).failed
    assert not build([new], d / "new", **QUIET).failed
    return SimpleNamespace(
        old_spec=old,
        new_spec=new,
        b_spec=old_b,
        old_out=d / "old",
        new_out=d / "new",
        old=_tree(d / "old" / NAME),
        new=_tree(d / "new" / NAME),
        support={f: (d / "new" / f).read_bytes() for f in SUPPORT},
    )


def _old_copy(refs, dest: Path) -> Path:
    shutil.copytree(refs.old_out, dest)
    return dest


def _state(out: Path, refs) -> str:
    """ "old" or "new": ``out/<name>`` is intact (manifest hashes), importable and equal to that build."""
    pkg = out / NAME
    man = json.loads((pkg / "manifest.json").read_text())
    assert set(man["files"]) | {"manifest.json"} == set(_tree(pkg))
    for f, digest in man["files"].items():
        assert hashlib.sha256((pkg / f).read_bytes()).hexdigest() == digest, f
    tree = _tree(pkg)
    assert tree in (refs.old, refs.new)
    mod = import_staged(out, NAME)
    assert mod.M(np.zeros(mod.NQ)).shape == (2, 2)
    return "old" if tree == refs.old else "new"


def _assert_clean(out: Path, refs) -> None:
    """Only the support files and the packages are left, the support files as a fresh build has them."""
    assert sorted(p.name for p in out.iterdir()) == sorted((*SUPPORT, NAME, NAME_B))
    assert not [p for p in (out / NAME).iterdir() if p.name.startswith(".")]
    assert {f: (out / f).read_bytes() for f in SUPPORT} == refs.support


def _recover(out: Path, refs) -> list[str]:
    """The next build after a kill: cleans up and leaves the new package."""
    lines: list[str] = []
    res = build([refs.new_spec], out, verify=False, compile_c=False, log=lines.append)
    assert not res.failed and res.built + res.skipped == [NAME], lines
    assert _tree(out / NAME) == refs.new
    _assert_clean(out, refs)
    return lines


def _killed_case(tmp_path, refs) -> Path:
    out = _old_copy(refs, tmp_path / "gen")
    with open(out / "__init__.py", "a") as fh:  # as written by an older generator: rewritten by the build
        fh.write("# older top-level file\n")
    return out


@pytest.mark.parametrize("phase", KILL_PHASES)
def test_kill_at_phase_leaves_old_or_new_package(tmp_path, refs, phase):
    out = _killed_case(tmp_path, refs)
    old_support = (out / "__init__.py").read_bytes()
    r = subprocess.run(_cmd(refs.new_spec, out), cwd=ROOT, env=_env(**{mb.KILL_ENV: phase}), capture_output=True)
    assert r.returncode == -signal.SIGKILL, r.stdout + r.stderr  # the hook fired
    assert _state(out, refs) == ("new" if phase == "exchanged" else "old")
    assert (out / "__init__.py").read_bytes() in (old_support, refs.support["__init__.py"])
    assert (out / mb.LOCK_NAME).exists()  # the dead build's lock file, its lock gone with it
    leftovers = [p.name for p in out.iterdir() if p.name.startswith((".stage-", ".__init__.py."))]
    assert bool(leftovers) == (phase != "locked"), leftovers
    lines = _recover(out, refs)
    assert any("leftover" in line for line in lines) == bool(leftovers), lines


@pytest.mark.parametrize("delay", [0.3, 0.55, 0.8, 1.05])
def test_kill_at_random_time_leaves_old_or_new_package(tmp_path, refs, delay):
    out = _killed_case(tmp_path, refs)
    proc = subprocess.Popen(
        _cmd(refs.new_spec, out), cwd=ROOT, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    time.sleep(delay)
    proc.kill()
    proc.wait()
    _state(out, refs)
    _recover(out, refs)


def _has_exchange(tmp_path: Path) -> bool:
    """Exchange two probe folders; True when it worked (and did swap their contents)."""
    a, b = tmp_path / "probe_a", tmp_path / "probe_b"
    for folder in (a, b):
        folder.mkdir()
        (folder / "x").write_text(folder.name)
    if not mb.exchange(a, b):
        return False
    assert ((a / "x").read_text(), (b / "x").read_text()) == ("probe_b", "probe_a")
    return True


def test_exchange_swaps_two_folders(tmp_path):
    if not _has_exchange(tmp_path):
        pytest.skip("no renameat2(RENAME_EXCHANGE) here: builds use the two-rename fallback")


def test_reader_never_sees_the_package_missing(tmp_path, refs):
    if not _has_exchange(tmp_path):
        pytest.skip("no renameat2(RENAME_EXCHANGE) here: the fallback has a moment without the folder")
    out = _old_copy(refs, tmp_path / "gen")
    init, manifest, stop = out / NAME / "__init__.py", out / NAME / "manifest.json", threading.Event()
    seen = {"checks": 0, "missing": 0, "bad manifest": 0}

    def reader():
        while not stop.is_set():
            seen["checks"] += 1
            if not os.path.exists(init):
                seen["missing"] += 1
            if seen["checks"] % 64 == 0:
                try:
                    json.loads(manifest.read_bytes())
                except (OSError, ValueError):
                    seen["bad manifest"] += 1

    thread = threading.Thread(target=reader)
    thread.start()
    try:
        for spec in (refs.new_spec, refs.old_spec, refs.new_spec):
            subprocess.run(_cmd(spec, out, "--force", "--no-verify"), cwd=ROOT, check=True, capture_output=True)
    finally:
        stop.set()
        thread.join()
    assert seen["missing"] == seen["bad manifest"] == 0 and seen["checks"] > 1000, seen
    assert _state(out, refs) == "new"


@pytest.mark.parametrize("start", ["old build", "empty"])
def test_two_builds_into_one_folder_serialize(tmp_path, refs, start):
    out = _old_copy(refs, tmp_path / "gen") if start == "old build" else tmp_path / "gen"
    procs = [
        subprocess.Popen(
            _cmd(refs.new_spec, out, "--force", "--no-verify"),
            cwd=ROOT,
            env=_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    runs = [(p.communicate(), p.returncode) for p in procs]
    for (stdout, stderr), rc in runs:
        assert rc == 0 and "Directory not empty" not in stderr + stdout and "Traceback" not in stderr, stdout + stderr
    assert _state(out, refs) == "new"
    if start == "empty":
        shutil.copytree(refs.old_out / NAME_B, out / NAME_B)
    _assert_clean(out, refs)


def test_a_build_waits_for_the_lock(tmp_path, refs):
    out = _old_copy(refs, tmp_path / "gen")
    with out_lock(out, log=lambda m: pytest.fail("the lock is free: must not wait")):
        proc = subprocess.Popen(
            _cmd(refs.new_spec, out, "--no-verify"),
            cwd=ROOT,
            env=_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        timer = threading.Timer(60, proc.kill)  # no hang if it never says it waits
        timer.daemon = True
        timer.start()
        first = proc.stdout.readline()
        assert first.startswith("waiting for another build of ") and str(out) in first, first
        time.sleep(0.5)
        assert proc.poll() is None and _tree(out / NAME) == refs.old
    rest = proc.communicate()[0]
    timer.cancel()
    assert proc.returncode == 0, rest
    assert _state(out, refs) == "new" and not (out / mb.LOCK_NAME).exists()


def test_next_build_removes_leftovers_of_killed_builds(tmp_path, refs):
    out = _old_copy(refs, tmp_path / "gen")
    (out / f".stage-{NAME}-1a2b3c4d" / NAME).mkdir(parents=True)
    (out / f".stage-{NAME}-1a2b3c4d" / NAME / "_kernels.py").write_text("half")
    (out / f".{NAME}.old-4242").mkdir()
    (out / "._support.py.9f8e7d6c").write_text("half")
    (out / NAME / f"._{NAME}.0123456789abcdef.so.x1y2z3").write_bytes(b"\x7fELF")
    (out / mb.LOCK_NAME).touch()  # left by a killed build: nobody holds its lock
    keep = {".gitignore": "*.so\n", "README.txt": "mine\n", f".{NAME}.notes": "mine\n"}
    for f, text in keep.items():
        (out / f).write_text(text)
    lines: list[str] = []
    assert build([refs.new_spec], out, verify=False, log=lines.append).built == [NAME]
    assert any("removed 4 leftover(s)" in line for line in lines), lines
    for f in keep:
        (out / f).unlink()
    _assert_clean(out, refs)
    assert _tree(out / NAME) == refs.new


def _edit(pkg: Path) -> str:
    with open(pkg / "_kernels.py", "a") as fh:
        fh.write("# edited by hand\n")
    return "_kernels.py"


def _old_manifest(pkg: Path) -> None:
    man = json.loads((pkg / "manifest.json").read_text())
    del man["files"]
    (pkg / "manifest.json").write_text(json.dumps(man))


def _delete(name: str):
    def damage(pkg: Path) -> str:
        (pkg / name).unlink()
        return name

    return damage


DAMAGE = {  # damage(package folder) -> the file the build must call damaged (None: no such line)
    "intact": lambda pkg: None,
    "edited _kernels.py": _edit,
    "deleted __init__.py": _delete("__init__.py"),
    "deleted .c": _delete(f"{NAME}.c"),
    "deleted manifest": _delete("manifest.json"),
    "manifest without files": _old_manifest,  # written before the integrity check: stale
}


@pytest.mark.parametrize("damage", DAMAGE)
def test_damaged_output_is_rebuilt(tmp_path, refs, damage):
    out = tmp_path / "gen"
    shutil.copytree(refs.new_out, out)
    broken = DAMAGE[damage](out / NAME)
    lines: list[str] = []
    compile_c = damage == "deleted .c" and shutil.which("cc") is not None  # the compile must not crash either
    res = build([refs.new_spec], out, verify=False, compile_c=compile_c, log=lines.append)
    assert not res.failed, res.failed
    assert (res.skipped if damage == "intact" else res.built) == [NAME]
    assert any(f"damaged: {broken}, rebuilding" in line for line in lines) == (broken is not None), lines
    assert _tree(out / NAME) == refs.new
    assert not compile_c or list((out / NAME).glob("*.so"))


def test_compile_package_survives_missing_c_files(tmp_path, refs):
    from modelgen.packages import compile_package

    pkg = tmp_path / NAME
    shutil.copytree(refs.new_out / NAME, pkg)
    (pkg / f"{NAME}.c").unlink()
    ok, note = compile_package(pkg, NAME)
    assert not ok and f"{NAME}.c" in note


def _crash_for(monkeypatch, name: str, exc: BaseException) -> None:
    import modelgen.derive as derive_module

    real = derive_module.derive

    def derive(spec, *a, **k):
        if spec.name == name:
            raise exc
        return real(spec, *a, **k)

    monkeypatch.setattr(derive_module, "derive", derive)


def test_a_crashing_spec_does_not_stop_the_others(tmp_path, refs, monkeypatch, capsys):
    out = _old_copy(refs, tmp_path / "gen")
    crash = _spec(tmp_path / "crash.yaml", "0.4", name=NAME_B)  # stale: would be rebuilt
    bad = tmp_path / "bad.yaml"
    bad.write_text(TEXT.replace("type: revolute", "type: revolut", 1))
    _crash_for(monkeypatch, NAME_B, IndexError("list index out of range"))
    before = _tree(out / NAME_B)
    args = ["--out", str(out), "--no-c", "--no-verify"]
    assert main(["build", str(crash), str(refs.new_spec), str(bad), *args]) == 2  # a spec error
    captured = capsys.readouterr()
    line = next(x for x in captured.err.splitlines() if x.startswith(f"[1/3] {NAME_B}: FAILED"))  # failures: stderr
    assert "previous output kept; internal error (please report): IndexError: list index out of range" in line
    assert "[3/3] error: " in captured.err and "built 1, up to date 0, failed 2" in captured.out
    assert _tree(out / NAME_B) == before and _state(out, refs) == "new"
    assert main(["build", str(crash), str(refs.new_spec), *args]) == 1  # no spec error: 1
    assert "built 0, up to date 1, failed 1" in capsys.readouterr().out
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_a_crash_after_staging_keeps_the_previous_package(tmp_path, refs, monkeypatch):
    out = _old_copy(refs, tmp_path / "gen")

    def swap(new, target):
        raise ZeroDivisionError("swap")

    monkeypatch.setattr(mb, "swap", swap)
    res = build([refs.new_spec], out, **QUIET)
    assert res.failed[NAME].startswith("internal error (please report): ZeroDivisionError: swap (at ")
    assert _state(out, refs) == "old"
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_keyboard_interrupt_stops_and_keeps_previous_output(tmp_path, refs, monkeypatch, capsys):
    out = _old_copy(refs, tmp_path / "gen")
    b = _spec(tmp_path / "b.yaml", "0.4", name=NAME_B)
    _crash_for(monkeypatch, NAME_B, KeyboardInterrupt())
    before = _tree(out)
    assert main(["build", str(refs.new_spec), str(b), "--out", str(out), "--no-c", "--no-verify"]) == 130
    assert "interrupted; previous output kept" in capsys.readouterr().err
    assert _tree(out) == before  # the staged first model was dropped, the lock file removed


def test_fallback_without_exchange_rename(tmp_path, refs, monkeypatch):
    out = _old_copy(refs, tmp_path / "gen")
    monkeypatch.setattr(mb, "_renameat2", lambda: None)
    assert build([refs.new_spec], out, **QUIET).built == [NAME]
    assert _state(out, refs) == "new"
    _assert_clean(out, refs)


@pytest.mark.parametrize("make", ["file", "under a file"])
def test_out_that_is_a_file_is_a_one_line_error(tmp_path, make):
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder")
    out = blocker if make == "file" else blocker / "gen"
    r = subprocess.run(_cmd(ROOT / "specs/seed003_planar_arm.yaml", out), cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.startswith(f"error: {out}: ") and r.stderr.count("\n") == 1, r.stderr
    assert blocker.read_text() == "not a folder"


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_modes_follow_the_umask(tmp_path, refs, umask):
    out = tmp_path / "gen"
    compile_c = shutil.which("cc") is not None
    previous = os.umask(umask)
    try:
        assert build([refs.new_spec], out, verify=False, compile_c=compile_c, log=lambda m: None).built == [NAME]
    finally:
        os.umask(previous)
    modes = {p.relative_to(tmp_path).as_posix(): p.stat().st_mode & 0o777 for p in [out, *out.rglob("*")]}
    want = {k: 0o777 & ~umask if (tmp_path / k).is_dir() or k.endswith(".so") else 0o666 & ~umask for k in modes}
    assert modes == want and len(modes) >= 11 + compile_c
