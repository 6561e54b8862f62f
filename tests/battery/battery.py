#!/usr/bin/env python3
"""Bad-input and edge-case battery for the `gaitlab` CLI.

    python3 tests/battery/battery.py --bin PATH/TO/gaitlab [--jobs N] [--only SUBSTRING]
                                     [--report FILE.md] [--list] [--keep] [--verbose]

Every case runs the prebuilt binary in its own fresh temporary folder (the cwd), after a setup
that creates the files it needs there (scenario and sweep TOML texts, a copy of the repository's
`scenarios/` and of the shipped URDF, pre-existing outputs with known content, symlinks, FIFOs,
character devices made with `os.mknod` inside that folder). It declares the EXPECTED outcome
under the intended behaviour of the CLI:

    0 success; 1 a run that started and then fell, diverged or was interrupted (its log is
    valid); 2 bad input (nothing written); 3 an output cannot be written. Every error is an
    `error: ...` line on stderr naming the file (or the `--set KEY=VALUE`) and the key, and the
    allowed range where there is one.

and is classified after the run as exactly one of

    crash     exit 101 or 134, killed by a signal, or "panicked" / "RUST_BACKTRACE" on stderr
    hang      not finished within its timeout (the process group is killed)
    damaged   a post-condition on data failed: a pre-existing file changed or vanished, a
              device / FIFO / symlink / folder replaced, a leftover `.partial` / `.replaced`,
              something written after an exit 2 or 3 ("nothing written"), an output the case
              says must not exist after a failing exit (a folder left by a failed merge, ...)
    accepted  a non-zero exit was expected but the exit was 0 (bad input accepted silently)
    vague     a wrong exit code otherwise (also: success expected but refused), stderr missing
              a needle or holding a forbidden text, or a success that did not deliver its output
    clean     everything as expected.

The exit status is 0 only when every case that ran is clean. Standard library only (Python 3.11).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import fnmatch
import hashlib
import json
import os
import re
import resource
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Callable, Iterable, Optional, Sequence, Union

REPO = Path(__file__).resolve().parent.parent.parent
SCENARIOS = REPO / "scenarios"
URDF_SRC = REPO / "assets" / "huang2001_biped.urdf"
IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
MCAP_MAGIC = b"\x89MCAP0\r\n"
CLASSES = ["crash", "hang", "damaged", "accepted", "vague", "clean"]
# Address-space cap of every gaitlab process (the machine is shared): a runaway allocation
# fails (and is then seen as a crash) instead of swapping the machine to death.
MEMORY_CAP = 8 << 30
CLAP_TIP = "-- -"  # clap's "tip: to pass '-1' as a value, use '-- -1'"

# --------------------------------------------------------------------------------------------
# Setup actions
# --------------------------------------------------------------------------------------------


class Ctx:
    """What a setup action or a check gets: the case folder, the binary, the run's result."""

    def __init__(self, case: "Case", root: Path, work: Path, binary: str):
        self.case = case
        self.root = root  # the case's own folder (work/ and scratch live in it)
        self.work = work  # cwd of the command
        self.binary = binary
        self.rc: Optional[int] = None
        self.stdout = b""
        self.stderr = b""
        self.fifo_data = b""

    @property
    def is_run(self) -> bool:
        return bool(self.case.argv) and self.case.argv[0] == "run"

    def p(self, rel: str) -> Path:
        return self.work / rel

    def run_bin(self, argv: Sequence[str], cwd: Optional[Path] = None, timeout: float = 60):
        return run_process(self.binary, argv, cwd or self.work, timeout)


class W:
    """Write a file (str: UTF-8 text, bytes: as is)."""

    def __init__(self, path: str, data: Union[str, bytes], mode: Optional[int] = None):
        self.path, self.data, self.mode = path, data, mode

    def apply(self, ctx: Ctx):
        p = ctx.p(self.path)
        p.parent.mkdir(parents=True, exist_ok=True)
        data = self.data.encode() if isinstance(self.data, str) else self.data
        p.write_bytes(data)
        if self.mode is not None:
            os.chmod(p, self.mode)


class Scen:
    """Copy the repository's scenarios/ to `scenarios/` (sweeps there use ../level_ground.toml)."""

    def apply(self, ctx: Ctx):
        shutil.copytree(SCENARIOS, ctx.p("scenarios"))


class Urdf:
    """Copy the shipped URDF to `path`, with text edits (old, new) applied (each must match)."""

    def __init__(self, path: str = "robot.urdf", edits: Sequence = (), raw: Optional[bytes] = None):
        self.path, self.edits, self.raw = path, edits, raw

    def apply(self, ctx: Ctx):
        text = URDF_SRC.read_text()
        for e in self.edits:
            if callable(e):
                text = e(text)
            else:
                old, new = e
                if old not in text:
                    raise RuntimeError(f"URDF edit: {old!r} not in the shipped URDF")
                text = text.replace(old, new, 1)
        p = ctx.p(self.path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(self.raw if self.raw is not None else text.encode())


def link_inertia(link: str, **attrs) -> Callable[[str], str]:
    """A URDF edit: set attributes of `<inertia>` (or `mass=`) inside `<link name="link">`."""

    def edit(text: str) -> str:
        start = text.index(f'<link name="{link}">')
        end = text.index("</link>", start)
        block = text[start:end]
        for k, v in attrs.items():
            if k == "mass":
                block, n = re.subn(r'<mass value="[^"]*"/>', f'<mass value="{v}"/>', block)
            else:
                block, n = re.subn(rf'{k}="[^"]*"', f'{k}="{v}"', block, count=1)
            if n != 1:
                raise RuntimeError(f"URDF edit: {k} not found in link {link}")
        return text[:start] + block + text[end:]

    return edit


class Link:
    def __init__(self, path: str, target: str):
        self.path, self.target = path, target

    def apply(self, ctx: Ctx):
        p = ctx.p(self.path)
        p.parent.mkdir(parents=True, exist_ok=True)
        os.symlink(self.target, p)


class Fifo:
    def __init__(self, path: str):
        self.path = path

    def apply(self, ctx: Ctx):
        os.mkfifo(ctx.p(self.path))


class Dev:
    """A character device in the case's own folder (root only), e.g. (1, 3) = null, (1, 7) = full."""

    def __init__(self, path: str, major: int, minor: int):
        self.path, self.major, self.minor = path, major, minor

    def apply(self, ctx: Ctx):
        os.mknod(ctx.p(self.path), stat.S_IFCHR | 0o666, os.makedev(self.major, self.minor))


class Dir:
    def __init__(self, path: str, mode: Optional[int] = None):
        self.path, self.mode = path, mode

    def apply(self, ctx: Ctx):
        ctx.p(self.path).mkdir(parents=True, exist_ok=True)
        if self.mode is not None:
            os.chmod(ctx.p(self.path), self.mode)


class Chmod:
    def __init__(self, path: str, mode: int):
        self.path, self.mode = path, mode

    def apply(self, ctx: Ctx):
        os.chmod(ctx.p(self.path), self.mode)


class Pre:
    """Run the binary as a setup step (e.g. the first shard of a study); must exit in `ok`."""

    def __init__(self, argv: Sequence[str], ok: Sequence[int] = (0,), timeout: float = 90):
        self.argv, self.ok, self.timeout = list(argv), tuple(ok), timeout


class Fn:
    """A Python edit of the case folder: fn(work: Path)."""

    def __init__(self, fn: Callable[[Path], None]):
        self.fn = fn

    def apply(self, ctx: Ctx):
        self.fn(ctx.work)


# --------------------------------------------------------------------------------------------
# Checks (post-conditions)
# --------------------------------------------------------------------------------------------

ALWAYS = "always"
OK = "ok"  # rc == 0
FAIL = "fail"  # rc != 0
# A failing exit that promises nothing was written: any but 0, and but 1 of `run` (a run that
# started and then fell, diverged or was interrupted writes a valid log and summary).
REFUSED = "refused"


def _when(when, rc: int, ctx: Optional["Ctx"] = None) -> bool:
    if when == ALWAYS:
        return True
    if when == OK:
        return rc == 0
    if when == FAIL:
        return rc != 0
    if when == REFUSED:
        return rc != 0 and not (rc == 1 and ctx is not None and ctx.is_run)
    if isinstance(when, int):
        return rc == when
    return rc in when


class Check:
    cls = "vague"
    when = OK

    def check(self, ctx: Ctx) -> Optional[str]:  # None: fine; else the failure
        raise NotImplementedError


def _kind(p: Path) -> str:
    try:
        m = os.lstat(p).st_mode
    except FileNotFoundError:
        return "missing"
    for k, f in (
        ("link", stat.S_ISLNK),
        ("file", stat.S_ISREG),
        ("dir", stat.S_ISDIR),
        ("fifo", stat.S_ISFIFO),
        ("chr", stat.S_ISCHR),
        ("blk", stat.S_ISBLK),
        ("sock", stat.S_ISSOCK),
    ):
        if f(m):
            return k
    return "other"


class Exists(Check):
    """`path` exists as `kind` (lstat: a symlink is "link")."""

    def __init__(self, path: str, kind: str = "file", when=OK, cls: str = "vague", nonempty=True):
        self.path, self.kind, self.when, self.cls, self.nonempty = path, kind, when, cls, nonempty

    def check(self, ctx):
        k = _kind(ctx.p(self.path))
        if k != self.kind:
            return f"{self.path}: expected a {self.kind}, found {k}"
        if self.kind == "file" and self.nonempty and ctx.p(self.path).stat().st_size == 0:
            return f"{self.path}: empty"
        return None


class Missing(Check):
    """`path` must not exist (default: after a failing exit; a violation is damage)."""

    def __init__(self, path: str, when=REFUSED, cls: str = "damaged"):
        self.path, self.when, self.cls = path, when, cls

    def check(self, ctx):
        k = _kind(ctx.p(self.path))
        return None if k == "missing" else f"{self.path} exists ({k}) and must not"


class Content(Check):
    """The bytes of `path` (following symlinks; "STDOUT" = stdout, "FIFO" = what the reader got)
    satisfy `pred(bytes) -> bool`; `what` says what was expected."""

    def __init__(self, path: str, pred: Callable[[bytes], bool], what: str, when=OK, cls="vague"):
        self.path, self.pred, self.what, self.when, self.cls = path, pred, what, when, cls

    def check(self, ctx):
        if self.path == "STDOUT":
            data = ctx.stdout
        elif self.path == "FIFO":
            data = ctx.fifo_data
        else:
            try:
                data = ctx.p(self.path).read_bytes()
            except OSError as e:
                return f"{self.path}: cannot read: {e}"
        try:
            ok = self.pred(data)
        except Exception as e:  # noqa: BLE001 - a predicate that throws is a failed check
            ok = False
            return f"{self.path}: not {self.what} ({type(e).__name__}: {e})"
        return None if ok else f"{self.path}: not {self.what} (got {data[:80]!r})"


def is_mcap(b: bytes) -> bool:
    return b.startswith(MCAP_MAGIC) and b.endswith(MCAP_MAGIC) and len(b) > 64


def json_obj(b: bytes) -> dict:
    return json.loads(b.decode())


def is_summary(b: bytes) -> bool:
    d = json_obj(b)
    return isinstance(d, dict) and "gaitlab_version" in d and "joints" in d


def Mcap(path: str, when=OK) -> Content:
    return Content(path, is_mcap, "a complete MCAP log (magic at both ends)", when)


def SummaryJson(path: str, when=OK, **fields) -> Content:
    def pred(b: bytes) -> bool:
        d = json_obj(b)
        if not is_summary(b):
            return False
        for k, v in fields.items():
            if callable(v):
                if not v(d.get(k)):
                    return False
            elif d.get(k) != v:
                return False
        return True

    what = "a summary.json" + (f" with {fields}" if fields else "")
    return Content(path, pred, what, when)


def PlanCsv(path: str, when=OK) -> Content:
    return Content(path, lambda b: b.startswith(b"t,phase,") and b.count(b"\n") > 10, "a plan CSV", when)


class StdoutHas(Content):
    def __init__(self, needle: str, when=OK):
        super().__init__("STDOUT", lambda b: needle.encode() in b, f"holding {needle!r}", when)


class SameAsRef(Check):
    """`path` has the same bytes as `ref_out` written by the binary run with `ref_argv` in a
    scratch folder (e.g. the plan of a `--set` on a dotted-key file against the same `--set` on
    the built-in default)."""

    def __init__(self, path: str, ref_argv: Sequence[str], ref_out: str, when=OK):
        self.path, self.ref_argv, self.ref_out, self.when = path, list(ref_argv), ref_out, when
        self.cls = "vague"

    def check(self, ctx):
        scratch = ctx.root / "_battery_ref"
        scratch.mkdir(exist_ok=True)
        r = ctx.run_bin(self.ref_argv, cwd=scratch)
        if r.rc != 0:
            return f"reference run {self.ref_argv} exited {r.rc}: {r.stderr[:200]!r}"
        try:
            a = ctx.p(self.path).read_bytes()
        except OSError as e:
            return f"{self.path}: {e}"
        b = (scratch / self.ref_out).read_bytes()
        return None if a == b else f"{self.path} differs from the reference {' '.join(self.ref_argv)}"


class Custom(Check):
    def __init__(self, fn: Callable[[Ctx], Optional[str]], when=OK, cls="vague"):
        self.fn, self.when, self.cls = fn, when, cls

    def check(self, ctx):
        return self.fn(ctx)


# --------------------------------------------------------------------------------------------
# Cases
# --------------------------------------------------------------------------------------------

Needle = Union[str, tuple]  # a tuple: any one of the alternatives


@dataclasses.dataclass
class Case:
    name: str
    argv: list
    exit: Union[int, tuple] = 2
    needles: Sequence[Needle] = ()  # stderr must contain (case-insensitive), when rc != 0
    absent: Sequence[str] = ()  # stderr must not contain, when rc != 0
    setup: Sequence = ()
    post: Sequence[Check] = ()
    may_change: Sequence[str] = ()  # globs of pre-existing paths that may change or go
    allow_new: Sequence[str] = ()  # globs of new paths allowed even after exit 2 / 3
    timeout: float = 30
    root: bool = False  # needs root (mknod)
    nonroot: bool = False  # meaningless as root (chmod 000 is no obstacle to root)
    fifo: Optional[str] = None  # a FIFO to read from while the command runs
    signal: Optional[tuple] = None  # (delay s, signal number) sent to the process group
    group: str = ""
    note: str = ""
    error_line: bool = True  # exit 2 / 3 must print an `error:` line
    # The command's own outputs: pre-existing ones may be replaced when it succeeds (exit 0,
    # even a wrong acceptance) or when a run ends with exit 1 (its log is valid).
    outputs: Sequence[str] = ("run.mcap", "summary.json", "plan.csv", "plots", "sweep-out", "out")

    @property
    def codes(self) -> tuple:
        return self.exit if isinstance(self.exit, tuple) else (self.exit,)


CASES: list[Case] = []


def case(name: str, argv: Sequence[str], **kw) -> Case:
    c = Case(name=name, argv=list(argv), **kw)
    CASES.append(c)
    return c


# --------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass
class Proc:
    rc: Optional[int]
    stdout: bytes
    stderr: bytes
    timed_out: bool
    seconds: float


def run_process(
    binary: str,
    argv: Sequence[str],
    cwd: Path,
    timeout: float,
    sig: Optional[tuple] = None,
    on_start: Optional[Callable[[], None]] = None,
) -> Proc:
    env = {k: v for k, v in os.environ.items() if not k.startswith("RUST_")}
    env["NO_COLOR"] = "1"
    t0 = time.monotonic()
    p = subprocess.Popen(
        [binary, *argv],
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        env=env,
    )
    try:
        resource.prlimit(p.pid, resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))
    except (OSError, ValueError, AttributeError):
        pass
    timer = None
    if sig is not None:
        delay, signum = sig

        def send():
            try:
                os.killpg(p.pid, signum)
            except ProcessLookupError:
                pass

        timer = threading.Timer(delay, send)
        timer.start()
    timed_out = False
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        timed_out = True
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        out, err = p.communicate()
    finally:
        if timer is not None:
            timer.cancel()
    return Proc(p.returncode, out, err, timed_out, time.monotonic() - t0)


class FifoReader(threading.Thread):
    """Reads a FIFO without blocking anyone: opened O_NONBLOCK before the command starts (so a
    writer's open never waits), polled until told to stop, then drained."""

    def __init__(self, path: Path):
        super().__init__(daemon=True)
        self.fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        self.data = bytearray()
        self.stop = threading.Event()

    def run(self):
        try:
            while True:
                try:
                    chunk = os.read(self.fd, 65536)
                except BlockingIOError:
                    chunk = None
                if chunk:
                    self.data += chunk
                    continue
                if self.stop.is_set():
                    break
                time.sleep(0.01)
        finally:
            os.close(self.fd)


def snapshot(root: Path) -> dict:
    """path (relative to the case folder) -> (kind, detail) for everything under it."""
    snap = {}

    def visit(p: Path):
        rel = p.relative_to(root).as_posix()
        if rel.startswith("_battery"):
            return
        st = os.lstat(p)
        m = st.st_mode
        if stat.S_ISLNK(m):
            snap[rel] = ("link", os.readlink(p))
        elif stat.S_ISREG(m):
            h = hashlib.sha256()
            try:
                with open(p, "rb") as f:
                    for chunk in iter(lambda: f.read(1 << 20), b""):
                        h.update(chunk)
                snap[rel] = ("file", h.hexdigest())
            except OSError as e:
                snap[rel] = ("file", f"unreadable: {e}")
        elif stat.S_ISDIR(m):
            snap[rel] = ("dir", "")
            try:
                for child in sorted(os.listdir(p)):
                    visit(p / child)
            except OSError:
                pass
        elif stat.S_ISFIFO(m):
            snap[rel] = ("fifo", "")
        elif stat.S_ISCHR(m):
            snap[rel] = ("chr", st.st_rdev)
        elif stat.S_ISBLK(m):
            snap[rel] = ("blk", st.st_rdev)
        else:
            snap[rel] = ("other", m)

    for child in sorted(os.listdir(root)):
        visit(root / child)
    return snap


def _glob(rel: str, globs: Iterable[str]) -> bool:
    # Paths are relative to the case folder; globs are written relative to work/.
    w = rel[len("work/"):] if rel.startswith("work/") else rel
    return any(fnmatch.fnmatchcase(w, g) or w == g or w.startswith(g.rstrip("/") + "/") for g in globs)


TEMP_NAME = re.compile(r"\.(partial|replaced)$")


@dataclasses.dataclass
class Result:
    case: Case
    cls: str
    rc: Optional[int]
    stderr: str
    reasons: list
    seconds: float


def has(hay: str, needle: Needle) -> bool:
    alts = needle if isinstance(needle, tuple) else (needle,)
    return any(a.lower() in hay.lower() for a in alts)


def crashed(p: Proc) -> bool:
    err = p.stderr.decode(errors="replace")
    return (
        (p.rc is not None and (p.rc in (101, 134) or p.rc < 0))
        or "panicked" in err
        or "RUST_BACKTRACE" in err
    )


def run_case(c: Case, binary: str, base: Path, keep: bool) -> Result:
    root = Path(tempfile.mkdtemp(prefix=re.sub(r"[^A-Za-z0-9_.-]", "_", c.name)[:60] + ".", dir=base))
    work = root / "work"
    work.mkdir()
    ctx = Ctx(c, root, work, binary)
    try:
        return _run_case(c, ctx)
    finally:
        if not keep:
            _rmtree(root)


def _rmtree(root: Path):
    def onerror(func, path, exc):
        try:
            os.chmod(os.path.dirname(path), 0o755)
            os.chmod(path, 0o755)
        except OSError:
            pass
        try:
            func(path)
        except OSError:
            pass

    for dirpath, dirnames, _ in os.walk(root):
        for d in dirnames:
            try:
                os.chmod(os.path.join(dirpath, d), 0o755, follow_symlinks=False)
            except OSError:
                pass
    shutil.rmtree(root, onerror=onerror)


def _run_case(c: Case, ctx: Ctx) -> Result:
    # Setup
    for s in c.setup:
        if isinstance(s, Pre):
            r = ctx.run_bin(s.argv, timeout=s.timeout)
            if r.timed_out or crashed(r) or r.rc not in s.ok:
                cls = "hang" if r.timed_out else "crash" if crashed(r) else "vague"
                err = r.stderr.decode(errors="replace")
                return Result(
                    c, cls, r.rc, err,
                    [f"setup step `gaitlab {' '.join(s.argv)}` exited {r.rc} (expected {s.ok})"],
                    r.seconds,
                )
        else:
            s.apply(ctx)
    before = snapshot(ctx.root)
    reader = None
    if c.fifo:
        reader = FifoReader(ctx.p(c.fifo))
        reader.start()
    proc = run_process(ctx.binary, c.argv, ctx.work, c.timeout, sig=c.signal)
    if reader is not None:
        reader.stop.set()
        reader.join(5)
        ctx.fifo_data = bytes(reader.data)
    ctx.rc, ctx.stdout, ctx.stderr = proc.rc, proc.stdout, proc.stderr
    after = snapshot(ctx.root)
    err = proc.stderr.decode(errors="replace")
    rc = proc.rc
    reasons: list = []

    def result(cls):
        return Result(c, cls, rc, err, reasons, proc.seconds)

    if proc.timed_out:
        reasons.append(f"no exit within {c.timeout} s (killed)")
        return result("hang")
    if crashed(proc):
        reasons.append("exit %s%s" % (rc, " (signal)" if rc is not None and rc < 0 else ""))
        return result("crash")

    # Damage: the data around the command.
    damage = []
    own = rc == 0 or (rc == 1 and ctx.is_run)
    for rel, (kind, detail) in before.items():
        if _glob(rel, c.may_change):
            continue
        if own and kind == "file" and _glob(rel, c.outputs) and after.get(rel, ("file",))[0] == "file":
            continue
        now = after.get(rel)
        if now is None:
            damage.append(f"{rel} ({kind}) vanished")
        elif now[0] != kind:
            damage.append(f"{rel}: was a {kind}, now a {now[0]}")
        elif now[1] != detail:
            damage.append(f"{rel}: {kind} changed" + (f" ({detail} -> {now[1]})" if kind == "link" else ""))
    new = [rel for rel in after if rel not in before]
    for rel in new:
        if TEMP_NAME.search(rel):
            damage.append(f"leftover temporary file {rel}")
    if rc in (2, 3):
        for rel in new:
            if not TEMP_NAME.search(rel) and not _glob(rel, c.allow_new):
                damage.append(f"exit {rc} but {rel} was written")
    checks = [k for k in c.post if _when(k.when, rc, ctx)]
    for k in checks:
        if k.cls == "damaged":
            msg = k.check(ctx)
            if msg:
                damage.append(msg)
    if damage:
        reasons.extend(damage)
        return result("damaged")

    if rc == 0 and 0 not in c.codes:
        reasons.append(f"expected exit {c.codes}")
        return result("accepted")
    if rc not in c.codes:
        reasons.append(f"exit {rc}, expected {c.codes}")
        return result("vague")
    vague = []
    if rc != 0:
        if rc in (2, 3) and c.error_line and "error:" not in err:
            vague.append("stderr has no `error:` line")
        # A needle must be found outside the echo of the user's own `--set KEY=VALUE` texts:
        # "(with --set limits.max_steps=100): unknown field `limits`" does not name the key.
        hay = err
        for i, a in enumerate(c.argv[:-1]):
            if a == "--set" and c.argv[i + 1]:
                hay = hay.replace(c.argv[i + 1], "")
        for n in c.needles:
            if not has(hay, n):
                vague.append(f"stderr lacks {n!r}" + (" (outside the --set echo)" if has(err, n) else ""))
        absent = list(c.absent) + ([".partial", ".replaced"] if rc in (2, 3) else [])
        for a in absent:
            if a.lower() in err.lower():
                vague.append(f"stderr holds {a!r}")
    for k in checks:
        if k.cls != "damaged":
            msg = k.check(ctx)
            if msg:
                vague.append(msg)
    if vague:
        reasons.extend(vague)
        return result("vague")
    return result("clean")


# --------------------------------------------------------------------------------------------
# Helpers for writing cases
# --------------------------------------------------------------------------------------------

D = ["--duration", "0.2"]  # every simulation case is short unless it is about the duration
NO_OUT_RUN = ("run.mcap", "summary.json")


def nothing(*paths: str) -> list:
    """Post-conditions: none of `paths` exists after a failing exit."""
    return [Missing(p) for p in paths]


def sweep_text(
    name: str = "st",
    key: str = "gait.h_ao",
    values: str = "[0.16, 0.2]",
    top: str = "",
    base: Optional[str] = None,
    sim: str = "duration = 0.2",
    extra: str = "",
    axis: Optional[str] = None,
) -> str:
    s = f'name = "{name}"\n'
    if base is not None:
        s += f'base = "{base}"\n'
    s += top
    s += f"\n[set.sim]\n{sim}\n{extra}\n"
    s += axis if axis is not None else f'[[axis]]\nkey = "{key}"\nvalues = {values}\n'
    return s


def truncate_mid_row(path: Path):
    b = path.read_bytes()
    lines = b.split(b"\n")
    # keep the header and a few rows, then half of the next row
    keep = b"\n".join(lines[:4]) + b"\n" + lines[4][: len(lines[4]) // 2]
    path.write_bytes(keep)


# ============================================================================================
# The cases
# ============================================================================================

# --- reference successes: the battery cannot pass on a binary that refuses everything -------
G = "reference"
case("ref/run_default_short", ["run", *D], exit=0, group=G,
     post=[Mcap("run.mcap"), SummaryJson("summary.json", sim_engine="tree", fell=False),
           StdoutHas("Wrote")])
case("ref/run_rapier_short", ["run", *D, "--set", 'sim.engine="rapier"'], exit=0, group=G,
     post=[Mcap("run.mcap"), SummaryJson("summary.json", sim_engine="rapier")])
case("ref/run_every_step", ["run", *D, "--every-step"], exit=0, group=G,
     post=[Mcap("run.mcap"), SummaryJson("summary.json")])
case("ref/plan_default", ["plan"], exit=0, group=G, post=[PlanCsv("plan.csv")])
case("ref/plan_plot", ["plan", "--plot", "plots"], exit=0, group=G,
     post=[PlanCsv("plan.csv"), Exists("plots/zmp_top_view.svg"), Exists("plots/foot_angle.svg"),
           Exists("plots/load_split.svg")])
case("ref/plan_rate_100", ["plan", "--rate", "100"], exit=0, group=G, post=[PlanCsv("plan.csv")])
case("ref/scenario_print_default", ["scenario", "--print-default"], exit=0, group=G,
     post=[StdoutHas("[gait]"), StdoutHas("[sim]")])
case("ref/model_builtin", ["model"], exit=0, group=G, post=[StdoutHas("l_knee")])
case("ref/model_file", ["model", "robot.urdf"], exit=0, group=G, setup=[Urdf()],
     post=[StdoutHas("l_knee")])
case("ref/version", ["--version"], exit=0, group=G, post=[StdoutHas("gaitlab")])
case("ref/help", ["--help"], exit=0, group=G, post=[StdoutHas("run")])
for sc in ["level_ground", "obstacle", "rough_terrain", "stairs_up"]:
    case(f"ref/plan_{sc}", ["plan", f"scenarios/{sc}.toml"], exit=0, group=G, setup=[Scen()],
         post=[PlanCsv("plan.csv")])
    case(f"ref/run_{sc}_short", ["run", f"scenarios/{sc}.toml", *D], exit=0, group=G,
         setup=[Scen()], post=[Mcap("run.mcap"), SummaryJson("summary.json")])
case("ref/run_overwrites_own_outputs", ["run", *D], exit=0, group=G,
     setup=[W("run.mcap", "old log"), W("summary.json", "old summary")],
     may_change=["run.mcap", "summary.json"],
     post=[Mcap("run.mcap"), SummaryJson("summary.json")])
case("ref/plan_overwrites_own_csv", ["plan"], exit=0, group=G, setup=[W("plan.csv", "old")],
     may_change=["plan.csv"], post=[PlanCsv("plan.csv")])
case("ref/run_output_in_new_subfolder", ["run", *D, "-o", "a/b/log.mcap", "--summary", "a/s.json"],
     exit=0, group=G, post=[Mcap("a/b/log.mcap"), SummaryJson("a/s.json")])
case("ref/empty_scenario_is_the_default", ["plan", "empty.toml"], exit=0, group=G,
     setup=[W("empty.toml", "")], post=[SameAsRef("plan.csv", ["plan"], "plan.csv")])
case("ref/whitespace_scenario", ["plan", "ws.toml"], exit=0, group=G,
     setup=[W("ws.toml", "\n\n   \t\n")], post=[PlanCsv("plan.csv")])
case("ref/comment_only_scenario", ["plan", "c.toml"], exit=0, group=G,
     setup=[W("c.toml", "# nothing here\n# [gait]\n")], post=[PlanCsv("plan.csv")])
case("ref/crlf_scenario", ["plan", "crlf.toml"], exit=0, group=G,
     setup=[W("crlf.toml", b"[gait]\r\nds = 0.4\r\n")],
     post=[SameAsRef("plan.csv", ["plan", "--set", "gait.ds=0.4"], "plan.csv")])
case("ref/scenario_via_symlink", ["plan", "link.toml"], exit=0, group=G,
     setup=[Scen(), Link("link.toml", "scenarios/obstacle.toml")], post=[PlanCsv("plan.csv")])
case("ref/scenario_name_with_spaces_and_unicode", ["plan", "my walk é.toml"], exit=0, group=G,
     setup=[W("my walk é.toml", "[gait]\nds = 0.45\n")], post=[PlanCsv("plan.csv")])
case("ref/urdf_relative_to_scenario_folder", ["plan", "sub/s.toml"], exit=0, group=G,
     setup=[Urdf("sub/robot.urdf"), W("sub/s.toml", '[robot]\nurdf = "robot.urdf"\n')],
     post=[PlanCsv("plan.csv")])
case("ref/set_bare_word_string", ["plan", "--set", "sim.servo=implicit"], exit=0, group=G,
     post=[PlanCsv("plan.csv")])
case("ref/set_spaces_around", ["plan", "--set", " gait.ds = 0.4 "], exit=0, group=G,
     post=[SameAsRef("plan.csv", ["plan", "--set", "gait.ds=0.4"], "plan.csv")])
case("ref/set_twice_last_wins", ["plan", "--set", "gait.ds=0.45", "--set", "gait.ds=0.4"], exit=0,
     group=G, post=[SameAsRef("plan.csv", ["plan", "--set", "gait.ds=0.4"], "plan.csv")])
case("ref/set_inline_table", ["run", *D, "--set", "servo.kp={ knee = 9000.0 }"], exit=0, group=G,
     post=[SummaryJson("summary.json", joints=lambda j: j["l_knee"]["servo_kp"] == 9000.0)])
case("ref/set_recorded_in_summary", ["run", *D, "--set", "gait.h_ao=0.2"], exit=0, group=G,
     post=[SummaryJson("summary.json", overrides=lambda o: o == ["gait.h_ao=0.2"])])
case("ref/small_dt_short_run", ["run", "--duration", "0.002", "--set", "sim.dt=1e-6"], exit=0,
     group=G, timeout=60, post=[Mcap("run.mcap")])
case("ref/fall_exits_1_with_valid_log",
     ["run", "--duration", "3", "--set", "control.feedforward=false", "--set",
      "servo.kp={hip_yaw=0.0,hip_roll=0.0,hip_pitch=0.0,knee=0.0,ankle_pitch=0.0,ankle_roll=0.0}"],
     exit=1, group=G, timeout=60,
     post=[Mcap("run.mcap", when=1), SummaryJson("summary.json", when=1, fell=True)])
case("ref/sigint_exits_1_with_valid_log", ["run", "--duration", "60"], exit=1, group=G,
     signal=(1.5, signal.SIGINT), timeout=60,
     post=[Mcap("run.mcap", when=1), SummaryJson("summary.json", when=1)])
case("ref/sigterm_exits_1_with_valid_log", ["run", "--duration", "60"], exit=1, group=G,
     signal=(1.5, signal.SIGTERM), timeout=60,
     post=[Mcap("run.mcap", when=1), SummaryJson("summary.json", when=1)])

# sweeps that work
ST = sweep_text(name="study_ab")
case("ref/sweep_small", ["sweep", "st.toml", "-o", "out", "--jobs", "1"], exit=0, group=G,
     timeout=90, setup=[W("st.toml", ST)],
     post=[Exists("out/summary.csv"), Exists("out/sizing.md"), Exists("out/cases/c0001/series.csv")])
case("ref/sweep_shipped_base", ["sweep", "scenarios/sweeps/s.toml", "-o", "out", "--jobs", "1"],
     exit=0, group=G, timeout=90,
     setup=[Scen(), W("scenarios/sweeps/s.toml", sweep_text(base="../level_ground.toml", values="[0.16]"))],
     post=[Exists("out/summary.csv")])
case("ref/sweep_range_axis", ["sweep", "st.toml", "-o", "out", "--jobs", "1"], exit=0, group=G,
     timeout=90, setup=[W("st.toml", sweep_text(axis='[[axis]]\nkey = "gait.h_ao"\nrange = [0.16, 0.2, 0.04]\n'))],
     post=[Exists("out/cases/c0001/series.csv"), Missing("out/cases/c0002", when=OK, cls="vague")])
case("ref/sweep_two_shards_shared_folder", ["sweep", "st.toml", "-o", "shared", "--shard", "1/2", "--jobs", "1"],
     exit=0, group=G, timeout=90,
     setup=[W("st.toml", ST), Pre(["sweep", "st.toml", "-o", "shared", "--shard", "0/2", "--jobs", "1"])],
     post=[Exists("shared/summary.csv"), Exists("shared/sizing.md")])
case("ref/sweep_same_shard_twice", ["sweep", "st.toml", "-o", "shared", "--shard", "0/2", "--jobs", "1"],
     exit=0, group=G, timeout=90, may_change=["shared/*"],
     setup=[W("st.toml", ST), Pre(["sweep", "st.toml", "-o", "shared", "--shard", "0/2", "--jobs", "1"])],
     post=[Exists("shared/cases/c0000/series.csv")])
SHARDS = [W("st.toml", ST),
          Pre(["sweep", "st.toml", "-o", "shard_a", "--shard", "0/2", "--jobs", "1"]),
          Pre(["sweep", "st.toml", "-o", "shard_b", "--shard", "1/2", "--jobs", "1"])]
case("ref/sweep_merge", ["sweep", "merge", "shard_a", "shard_b", "-o", "merged"], exit=0, group=G,
     timeout=90, setup=SHARDS,
     post=[Exists("merged/summary.csv"), Exists("merged/sizing.md"),
           Exists("merged/cases/c0000/series.csv"), Exists("merged/cases/c0001/series.csv")])

# --- 1. negative planned margin -------------------------------------------------------------
G = "margin"
NEG = ["--set", "gait.ds=0.7", "--set", "gait.tc=0.7"]
case("margin/plan_refused", ["plan", *NEG], group=G,
     needles=["margin", "search.allow_negative_margin"], post=nothing("plan.csv"))
case("margin/run_refused", ["run", *NEG, *D], group=G,
     needles=["margin", "search.allow_negative_margin"], post=nothing(*NO_OUT_RUN))
case("margin/plan_refused_keeps_old_csv", ["plan", *NEG], group=G, setup=[W("plan.csv", "old")],
     needles=["margin"])
case("margin/file_refused", ["plan", "neg.toml"], group=G,
     setup=[W("neg.toml", "[gait]\nds = 0.7\ntc = 0.7\n")],
     needles=["margin", "search.allow_negative_margin", "neg.toml"])
case("margin/plan_allowed_by_set", ["plan", *NEG, "--set", "search.allow_negative_margin=true"],
     exit=0, group=G, post=[PlanCsv("plan.csv")])
case("margin/run_allowed_by_file", ["run", "neg.toml", *D], exit=(0, 1), group=G,
     setup=[W("neg.toml", "[gait]\nds = 0.7\ntc = 0.7\n\n[search]\nallow_negative_margin = true\n")],
     post=[Mcap("run.mcap", when=(0, 1))],
     note="allowed: the run may walk or fall (exit 0 or 1), it must run")
case("margin/allow_wrong_type", ["plan", "--set", 'search.allow_negative_margin="yes"'], group=G,
     needles=["search.allow_negative_margin", "bool"], post=nothing("plan.csv"))

# --- 2. time step against the contact stiffness ---------------------------------------------
G = "dt_vs_stiffness"
for eng in ["tree", "rapier"]:
    for em in ["1e9", "1e10", "1e12"]:
        case(f"stiff/run_e_m_{em}_{eng}", ["run", *D, "--set", f"contact.e_m={em}", "--set", f'sim.engine="{eng}"'],
             group=G, needles=["sim.dt", "contact.e_m"], post=nothing(*NO_OUT_RUN), timeout=30)
case("stiff/run_e_m_1e9_file", ["run", "stiff.toml", *D], group=G,
     setup=[W("stiff.toml", "[contact]\ne_m = 1e9\n")], needles=["sim.dt", "contact.e_m", "stiff.toml"],
     post=nothing(*NO_OUT_RUN))
case("stiff/run_e_m_1e9_small_dt_ok", ["run", *D, "--set", "contact.e_m=1e9", "--set", "sim.dt=0.0001"],
     exit=0, group=G, post=[Mcap("run.mcap"), SummaryJson("summary.json")])
case("stiff/run_e_m_1e9_small_dt_rapier_ok",
     ["run", *D, "--set", "contact.e_m=1e9", "--set", "sim.dt=0.0001", "--set", 'sim.engine="rapier"'],
     exit=0, group=G, timeout=60, post=[Mcap("run.mcap")])
case("stiff/run_spring_damper_k_f_1e10", ["run", *D, "--set", 'contact.law="spring_damper"', "--set", "contact.k_f=1e10"],
     group=G, needles=["sim.dt"], post=nothing(*NO_OUT_RUN),
     note="extrapolation: the stiffness check also covers eq. (19)'s spring")
case("stiff/sweep_case_e_m_1e10", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(extra="[set.contact]\ne_m = 1e10\n"))],
     needles=["sim.dt"], post=nothing("out"),
     note="extrapolation: a sweep checks every case before running, this check too")

# --- 3. outputs never replace what is not ours ----------------------------------------------
G = "outputs"
case("out/run_o_char_device_null", ["run", *D, "-o", "null"], exit=0, group=G, root=True,
     setup=[Dev("null", 1, 3)], post=[SummaryJson("summary.json")])
case("out/run_summary_char_device_null", ["run", *D, "--summary", "null"], exit=0, group=G, root=True,
     setup=[Dev("null", 1, 3)], post=[Mcap("run.mcap")])
case("out/plan_o_char_device_null", ["plan", "-o", "null"], exit=0, group=G, root=True,
     setup=[Dev("null", 1, 3)])
case("out/run_o_char_device_full", ["run", *D, "-o", "full"], exit=3, group=G, root=True,
     setup=[Dev("full", 1, 7)], needles=["full"], allow_new=["summary.json"],
     note="the summary may or may not be written when the log fails")
case("out/run_summary_char_device_full", ["run", *D, "--summary", "full"], exit=3, group=G, root=True,
     setup=[Dev("full", 1, 7)], needles=["full"], allow_new=["run.mcap"])
case("out/plan_o_char_device_full", ["plan", "-o", "full"], exit=3, group=G, root=True,
     setup=[Dev("full", 1, 7)], needles=["full"])
case("out/run_o_symlink_to_full", ["run", *D, "-o", "log.mcap"], exit=3, group=G, root=True,
     setup=[Dev("full", 1, 7), Link("log.mcap", "full")], needles=[("log.mcap", "full")], allow_new=["summary.json"])
case("out/run_summary_fifo", ["run", *D, "--summary", "fifo.json"], exit=0, group=G,
     setup=[Fifo("fifo.json")], fifo="fifo.json",
     post=[Content("FIFO", is_summary, "summary JSON read from the FIFO"), Mcap("run.mcap")])
case("out/plan_o_fifo", ["plan", "-o", "fifo.csv"], exit=0, group=G,
     setup=[Fifo("fifo.csv")], fifo="fifo.csv",
     post=[Content("FIFO", lambda b: b.startswith(b"t,phase,"), "plan CSV read from the FIFO")])
case("out/run_o_fifo", ["run", *D, "-o", "fifo.mcap"], exit=(0, 3), group=G,
     setup=[Fifo("fifo.mcap")], fifo="fifo.mcap", needles=["fifo.mcap"], allow_new=["summary.json"],
     note="an MCAP log onto a FIFO: written in place or refused (exit 3), the FIFO kept either way")
case("out/run_summary_dev_stdout", ["run", *D, "--summary", "stdout"], exit=0, group=G,
     setup=[Link("stdout", "/dev/stdout")],
     post=[Content("STDOUT", lambda b: b'"gaitlab_version"' in b, "the summary JSON on stdout"), Mcap("run.mcap")],
     note="./stdout -> /dev/stdout: the system's /dev/stdout is never named (an old binary would replace it)")
case("out/run_summary_proc_self_fd_1", ["run", *D, "--summary", "/proc/self/fd/1"], exit=0, group=G,
     post=[Content("STDOUT", lambda b: b'"gaitlab_version"' in b, "the summary JSON on stdout")])
case("out/plan_o_dev_stdout", ["plan", "--rate", "10", "-o", "stdout"], exit=0, group=G,
     setup=[Link("stdout", "/dev/stdout")],
     post=[Content("STDOUT", lambda b: b"t,phase," in b, "the plan CSV on stdout")])
case("out/run_o_symlink_to_file", ["run", *D, "-o", "link.mcap"], exit=0, group=G,
     setup=[W("target.mcap", "old log"), Link("link.mcap", "target.mcap")], may_change=["target.mcap"],
     post=[Exists("link.mcap", "link"), Mcap("target.mcap")])
case("out/run_summary_symlink_to_file", ["run", *D, "--summary", "link.json"], exit=0, group=G,
     setup=[W("real.json", "{}"), Link("link.json", "real.json")], may_change=["real.json"],
     post=[Exists("link.json", "link"), SummaryJson("real.json")])
case("out/plan_o_symlink_to_file", ["plan", "-o", "link.csv"], exit=0, group=G,
     setup=[W("real.csv", "old"), Link("link.csv", "real.csv")], may_change=["real.csv"],
     post=[Exists("link.csv", "link"), PlanCsv("real.csv")])
case("out/run_o_symlink_into_subfolder", ["run", *D, "-o", "link.mcap"], exit=0, group=G,
     setup=[W("logs/target.mcap", "old"), Link("link.mcap", "logs/target.mcap")], may_change=["logs/target.mcap"],
     post=[Mcap("logs/target.mcap")])
case("out/run_o_symlink_chain", ["run", *D, "-o", "a.mcap"], exit=0, group=G,
     setup=[W("c.mcap", "old"), Link("b.mcap", "c.mcap"), Link("a.mcap", "b.mcap")], may_change=["c.mcap"],
     post=[Mcap("c.mcap")])
case("out/run_o_dangling_symlink", ["run", *D, "-o", "link.mcap"], exit=0, group=G,
     setup=[Link("link.mcap", "new_target.mcap")], post=[Mcap("new_target.mcap")],
     note="a symlink to a file not yet there: the target is created, the link kept")
case("out/run_o_folder", ["run", *D, "-o", "adir.mcap"], exit=3, group=G, setup=[Dir("adir.mcap")],
     needles=["adir.mcap"], post=nothing("summary.json"))
case("out/run_o_folder_with_content", ["run", *D, "-o", "adir"], exit=3, group=G,
     setup=[W("adir/keep.txt", "keep me")], needles=["adir"], post=nothing("summary.json"))
case("out/run_summary_folder", ["run", *D, "--summary", "sdir"], exit=3, group=G, setup=[Dir("sdir")],
     needles=["sdir"], post=nothing("run.mcap"))
case("out/plan_o_folder", ["plan", "-o", "pdir"], exit=3, group=G, setup=[Dir("pdir")], needles=["pdir"])
case("out/plan_o_folder_with_plot", ["plan", "-o", "pdir", "--plot", "plots"], exit=3, group=G,
     setup=[Dir("pdir")], needles=["pdir"], post=nothing("plots"))
case("out/run_o_dot", ["run", *D, "-o", "."], exit=3, group=G, post=nothing("summary.json"))
case("out/plan_o_dot", ["plan", "-o", "."], exit=3, group=G)
case("out/run_o_empty_path", ["run", *D, "-o", ""], exit=(2, 3), group=G, post=nothing("summary.json"))
case("out/run_summary_empty_path", ["run", *D, "--summary", ""], exit=(2, 3), group=G, post=nothing("run.mcap"))
case("out/plan_o_empty_path", ["plan", "-o", ""], exit=(2, 3), group=G)
case("out/run_o_under_a_file", ["run", *D, "-o", "notadir/x.mcap"], exit=3, group=G,
     setup=[W("notadir", "a file")], needles=["notadir"], post=nothing("summary.json"))
case("out/run_summary_under_a_file", ["run", *D, "--summary", "notadir/s.json"], exit=3, group=G,
     setup=[W("notadir", "a file")], needles=["notadir"], post=nothing("run.mcap"))
case("out/plan_o_under_a_file", ["plan", "-o", "notadir/p.csv"], exit=3, group=G,
     setup=[W("notadir", "a file")], needles=["notadir"])
case("out/plan_plot_is_a_file", ["plan", "--plot", "plotfile"], exit=3, group=G,
     setup=[W("plotfile", "a file")], needles=["plotfile"], post=nothing("plan.csv"))
case("out/plan_plot_under_a_file", ["plan", "--plot", "notadir/plots"], exit=3, group=G,
     setup=[W("notadir", "a file")], needles=["notadir"], post=nothing("plan.csv"))
case("out/plan_plot_is_a_file_keeps_old_csv", ["plan", "--plot", "plotfile"], exit=3, group=G,
     setup=[W("plotfile", "a file"), W("plan.csv", "old csv")], needles=["plotfile"])
case("out/sweep_o_is_a_file", ["sweep", "st.toml", "-o", "outfile"], exit=3, group=G,
     setup=[W("st.toml", ST), W("outfile", "a file")], needles=["outfile"])
case("out/sweep_o_under_a_file", ["sweep", "st.toml", "-o", "notadir/out"], exit=3, group=G,
     setup=[W("st.toml", ST), W("notadir", "a file")], needles=["notadir"])
case("out/merge_o_is_a_file", ["sweep", "merge", "shard_a", "shard_b", "-o", "outfile"], exit=3, group=G,
     timeout=90, setup=[*SHARDS, W("outfile", "a file")], needles=["outfile"])
case("out/run_same_o_and_summary", ["run", *D, "-o", "x.out", "--summary", "x.out"], group=G,
     needles=["x.out"], post=nothing("x.out"))
case("out/run_same_o_and_summary_dot_slash", ["run", *D, "-o", "./x.out", "--summary", "x.out"], group=G,
     needles=["x.out"], post=nothing("x.out"))
case("out/run_same_o_and_summary_dotdot", ["run", *D, "-o", "sub/../x.out", "--summary", "x.out"], group=G,
     setup=[Dir("sub")], needles=["x.out"], post=nothing("x.out"))
case("out/run_same_o_and_summary_via_symlink", ["run", *D, "-o", "x.out", "--summary", "alias.out"], group=G,
     setup=[W("x.out", "old"), Link("alias.out", "x.out")], needles=[("x.out", "alias.out")],
     note="extrapolation: a symlink aliasing the other output is the same path")
case("out/run_same_o_and_summary_keeps_old", ["run", *D, "-o", "x.out", "--summary", "x.out"], group=G,
     setup=[W("x.out", "old")], needles=["x.out"])
LONG_MCAP = "m" * 245 + ".mcap"
LONG_JSON = "s" * 245 + ".json"
LONG_CSV = "p" * 246 + ".csv"
assert len(LONG_MCAP) == len(LONG_JSON) == len(LONG_CSV) == 250
case("out/run_o_250_char_name", ["run", *D, "-o", LONG_MCAP], exit=(0, 3), group=G,
     needles=[LONG_MCAP], absent=["." + LONG_MCAP], allow_new=["summary.json"],
     post=[Mcap(LONG_MCAP)])
case("out/run_summary_250_char_name", ["run", *D, "--summary", LONG_JSON], exit=(0, 3), group=G,
     needles=[LONG_JSON], absent=["." + LONG_JSON], allow_new=["run.mcap"],
     post=[SummaryJson(LONG_JSON)])
case("out/plan_o_250_char_name", ["plan", "-o", LONG_CSV], exit=(0, 3), group=G,
     needles=[LONG_CSV], absent=["." + LONG_CSV], post=[PlanCsv(LONG_CSV)])
TOO_LONG = "t" * 252 + ".mcap"
case("out/run_o_name_too_long", ["run", *D, "-o", TOO_LONG], exit=3, group=G,
     needles=[TOO_LONG], absent=["." + TOO_LONG], post=nothing("summary.json"))
case("out/plan_o_name_too_long", ["plan", "-o", "q" * 253 + ".csv"], exit=3, group=G, needles=["q" * 253 + ".csv"])
case("out/run_o_folder_name_too_long", ["run", *D, "-o", "d" * 300 + "/x.mcap"], exit=3, group=G,
     needles=["d" * 300], post=nothing("summary.json"))
case("out/run_o_read_only_folder", ["run", *D, "-o", "ro/x.mcap"], exit=3, group=G, nonroot=True,
     setup=[Dir("ro", 0o555)], needles=["ro/x.mcap"], post=nothing("summary.json"))
case("out/plan_o_read_only_folder", ["plan", "-o", "ro/p.csv"], exit=3, group=G, nonroot=True,
     setup=[Dir("ro", 0o555)], needles=["ro/p.csv"])
case("out/run_o_in_procfs", ["run", *D, "-o", "/proc/self/x.mcap"], exit=3, group=G,
     needles=["/proc/self/x.mcap"], post=nothing("summary.json"),
     note="a folder nobody (not even root) can create files in: procfs")
case("out/plan_o_in_procfs", ["plan", "-o", "/proc/self/p.csv"], exit=3, group=G, needles=["/proc/self/p.csv"])
case("out/bad_input_keeps_old_outputs", ["run", "--set", "gait.td=2.0", *D], group=G,
     setup=[W("run.mcap", "previous"), W("summary.json", "previous")], needles=["gait.td"])
case("out/bad_input_keeps_old_plan_and_plots", ["plan", "--set", "gait.td=2.0", "--plot", "plots"], group=G,
     setup=[W("plan.csv", "previous"), W("plots/zmp_x.svg", "previous")], needles=["gait.td"])

# --- 4. studies -----------------------------------------------------------------------------
G = "studies"
ST_B = sweep_text(name="study_ab", values="[0.16, 0.23]")
ST_C = sweep_text(name="study_ab", sim="duration = 0.25")
STUDY = ("study_ab", "c0000", "c0001")
case("study/shards_of_different_sweeps_one_folder", ["sweep", "b.toml", "-o", "shared", "--shard", "1/2", "--jobs", "1"],
     group=G, timeout=90,
     setup=[W("a.toml", ST), W("b.toml", ST_B), Pre(["sweep", "a.toml", "-o", "shared", "--shard", "0/2", "--jobs", "1"])],
     needles=[STUDY], post=nothing("shared/summary.csv", "shared/cases/c0001"))
case("study/shards_of_different_sweeps_reverse", ["sweep", "a.toml", "-o", "shared", "--shard", "0/2", "--jobs", "1"],
     group=G, timeout=90,
     setup=[W("a.toml", ST), W("b.toml", ST_B), Pre(["sweep", "b.toml", "-o", "shared", "--shard", "1/2", "--jobs", "1"])],
     needles=[STUDY], post=nothing("shared/summary.csv", "shared/cases/c0000"))
case("study/shards_differing_in_set", ["sweep", "c.toml", "-o", "shared", "--shard", "1/2", "--jobs", "1"],
     group=G, timeout=90,
     setup=[W("a.toml", ST), W("c.toml", ST_C), Pre(["sweep", "a.toml", "-o", "shared", "--shard", "0/2", "--jobs", "1"])],
     needles=[STUDY], post=nothing("shared/summary.csv", "shared/cases/c0001"))
case("study/shards_differing_in_base_content", ["sweep", "two/s.toml", "-o", "shared", "--shard", "1/2", "--jobs", "1"],
     group=G, timeout=90,
     setup=[W("one/base.toml", "[gait]\nsteps = 10\n"), W("two/base.toml", "[gait]\nsteps = 8\n"),
            W("one/s.toml", sweep_text(name="study_ab", base="base.toml")),
            W("two/s.toml", sweep_text(name="study_ab", base="base.toml")),
            Pre(["sweep", "one/s.toml", "-o", "shared", "--shard", "0/2", "--jobs", "1"])],
     needles=[STUDY], post=nothing("shared/summary.csv", "shared/cases/c0001"))


def edit_case_toml(rel: str):
    def fn(work: Path):
        p = work / rel
        t = p.read_text()
        t2 = t.replace("0.16", "0.17", 1)
        assert t2 != t, f"{rel}: no 0.16 to edit"
        p.write_text(t2)
    return fn


def corrupt(rel: str, how: str):
    def fn(work: Path):
        p = work / rel
        if how == "truncate":
            truncate_mid_row(p)
        elif how == "delete":
            p.unlink()
        elif how == "empty":
            p.write_bytes(b"")
        elif how == "garbage":
            p.write_bytes(b"\x00\xffnot json{{{")
        elif how == "bad_row":
            p.write_bytes(p.read_bytes() + b"abc,def\n")
        elif how == "rmtree":
            shutil.rmtree(p)
        else:
            raise ValueError(how)
    return fn


MERGE = ["sweep", "merge", "shard_a", "shard_b", "-o", "merged"]
for what, rel, how, needle in [
    ("edited_case_toml", "shard_a/cases/c0000/case.toml", None, "c0000"),
    ("truncated_series_csv", "shard_b/cases/c0001/series.csv", "truncate", "c0001"),
    ("series_csv_bad_row", "shard_a/cases/c0000/series.csv", "bad_row", "c0000"),
    ("series_csv_deleted", "shard_b/cases/c0001/series.csv", "delete", "c0001"),
    ("series_csv_empty", "shard_b/cases/c0001/series.csv", "empty", "c0001"),
    ("summary_json_deleted", "shard_a/cases/c0000/summary.json", "delete", "c0000"),
    ("summary_json_garbage", "shard_a/cases/c0000/summary.json", "garbage", "c0000"),
    ("case_toml_deleted", "shard_a/cases/c0000/case.toml", "delete", "c0000"),
    ("sweep_json_deleted", "shard_b/sweep.json", "delete", "shard_b"),
    ("sweep_json_garbage", "shard_b/sweep.json", "garbage", "shard_b"),
    ("cases_folder_deleted", "shard_b/cases", "rmtree", ("shard_b", "c0001")),
]:
    fn = edit_case_toml(rel) if how is None else corrupt(rel, how)
    case(f"study/merge_refuses_{what}", MERGE, group=G, timeout=90, setup=[*SHARDS, Fn(fn)],
         needles=[needle], post=nothing("merged"))
case("study/merge_refuses_edited_case_toml_unsharded", ["sweep", "merge", "done", "-o", "merged"], group=G,
     timeout=90,
     setup=[W("st.toml", ST), Pre(["sweep", "st.toml", "-o", "done", "--jobs", "1"]),
            Fn(edit_case_toml("done/cases/c0000/case.toml"))],
     needles=["c0000"], post=nothing("merged"))
case("study/merge_refuses_truncated_series_unsharded", ["sweep", "merge", "done", "-o", "merged"], group=G,
     timeout=90,
     setup=[W("st.toml", ST), Pre(["sweep", "st.toml", "-o", "done", "--jobs", "1"]),
            Fn(corrupt("done/cases/c0001/series.csv", "truncate"))],
     needles=["c0001"], post=nothing("merged"))
case("study/merge_incomplete_set", ["sweep", "merge", "shard_a", "-o", "merged"], group=G, timeout=90,
     setup=SHARDS, needles=["c0001"], post=nothing("merged"))
case("study/merge_different_sweeps", ["sweep", "merge", "shard_a", "other_b", "-o", "merged"], group=G,
     timeout=90,
     setup=[*SHARDS, W("b.toml", ST_B), Pre(["sweep", "b.toml", "-o", "other_b", "--shard", "1/2", "--jobs", "1"])],
     needles=[("other_b", "shard_a", "sweep.json")], post=nothing("merged"))
case("study/merge_missing_folder", ["sweep", "merge", "shard_a", "nosuch_dir", "-o", "merged"], group=G,
     timeout=90, setup=SHARDS, needles=["nosuch_dir"], post=nothing("merged"))
case("study/merge_empty_folder", ["sweep", "merge", "empty_dir", "-o", "merged"], group=G,
     setup=[Dir("empty_dir")], needles=["empty_dir"], post=nothing("merged"))
case("study/merge_foreign_folder", ["sweep", "merge", "foreign", "-o", "merged"], group=G,
     setup=[W("foreign/notes.txt", "hello"), W("foreign/cases/x/y.txt", "z")], needles=["foreign"],
     post=nothing("merged"))
case("study/merge_a_file", ["sweep", "merge", "afile", "-o", "merged"], group=G,
     setup=[W("afile", "just a file")], needles=["afile"], post=nothing("merged"))
case("study/merge_no_folders", ["sweep", "merge", "-o", "merged"], group=G, post=nothing("merged"))
case("study/merge_sweep_json_not_a_study", ["sweep", "merge", "fake", "-o", "merged"], group=G,
     setup=[W("fake/sweep.json", '{"hello": 1}'), Dir("fake/cases")], needles=["fake"], post=nothing("merged"))
# duplicate axes
case("study/duplicate_axis_key", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(axis='[[axis]]\nkey = "gait.h_ao"\nvalues = [0.16]\n\n'
                                        '[[axis]]\nkey = "gait.h_ao"\nvalues = [0.2]\n'))],
     needles=["gait.h_ao"], post=nothing("out"))
case("study/duplicate_axis_key_via_table", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(axis='[[axis]]\nkey = "gait"\nvalues = [{ h_ao = 0.16 }]\n\n'
                                        '[[axis]]\nkey = "gait.h_ao"\nvalues = [0.2]\n'))],
     needles=["h_ao"], post=nothing("out"))
# ranges
for what, rng, needles in [
    ("tiny_step", "[0.16, 0.2, 1e-300]", ["range"]),
    ("huge_span", "[0, 1e300, 1]", ["range"]),
    ("zero_values_stop_below_start", "[0.2, 0.16, 0.01]", ["range"]),
    ("zero_step", "[0.16, 0.2, 0]", ["range"]),
    ("negative_step", "[0.16, 0.2, -0.01]", ["range"]),
    ("above_max_values", "[0, 10000, 1]", ["range"]),
    ("nan_start", "[nan, 0.2, 0.01]", ["range"]),
    ("inf_stop", "[0.16, inf, 0.01]", ["range"]),
    ("two_elements", "[0.16, 0.2]", ["range"]),
    ("four_elements", "[0.16, 0.2, 0.01, 1]", ["range"]),
    ("strings", '["a", "b", "c"]', ["range"]),
    ("not_an_array", "0.16", ["range"]),
]:
    case(f"study/range_{what}", ["sweep", "st.toml", "-o", "out"], group=G, timeout=20,
         setup=[W("st.toml", sweep_text(axis=f'[[axis]]\nkey = "gait.h_ao"\nrange = {rng}\n'))],
         needles=needles, post=nothing("out"))
case("study/grid_above_max_cases", ["sweep", "st.toml", "-o", "out"], group=G, timeout=20,
     setup=[W("st.toml", sweep_text(axis='[[axis]]\nkey = "gait.h_ao"\nrange = [0.16, 0.26, 0.001]\n\n'
                                        '[[axis]]\nkey = "gait.q_b"\nrange = [-0.2, 0.0, 0.002]\n'))],
     needles=[("10000", "10 000", "10,000")], post=nothing("out"))
case("study/range_values_out_of_scenario_range", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(axis='[[axis]]\nkey = "gait.h_ao"\nrange = [0.16, 2.0, 0.5]\n'))],
     needles=["gait.h_ao", "st.toml"], post=nothing("out"))
case("study/values_and_range", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(axis='[[axis]]\nkey = "gait.h_ao"\nvalues = [0.16]\nrange = [0.16, 0.2, 0.04]\n'))],
     needles=[("range", "values")], post=nothing("out"))
case("study/neither_values_nor_range", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(axis='[[axis]]\nkey = "gait.h_ao"\n'))],
     needles=[("range", "values")], post=nothing("out"))
case("study/empty_values", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(values="[]"))], needles=["values"], post=nothing("out"))
case("study/values_wrong_type", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(values='["high", "low"]'))], needles=["gait.h_ao"], post=nothing("out"))
case("study/unknown_axis_key", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(key="gait.hao"))], needles=["hao"], post=nothing("out"))
case("study/unknown_axis_section", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(key="physics.g"))], needles=["physics"], post=nothing("out"))
case("study/empty_axis_key", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(key=""))], needles=["key"], post=nothing("out"))
case("study/axis_key_double_dot", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(key="gait..h_ao"))], needles=["gait..h_ao"], post=nothing("out"))
case("study/axis_key_into_a_value", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(key="gait.ds.x"))], needles=["gait.ds"], post=nothing("out"))
case("study/axis_unknown_field", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(axis='[[axis]]\nkey = "gait.h_ao"\nvalues = [0.16]\nstep = 1\n'))],
     needles=["step"], post=nothing("out"))
case("study/no_axis", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(axis=""))], needles=["axis"], post=nothing("out"))
case("study/unknown_top_key", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(top="colour = \"red\"\n"))], needles=["colour"], post=nothing("out"))
case("study/mcap_wrong_type", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(top="mcap = \"yes\"\n"))], needles=["mcap"], post=nothing("out"))
case("study/plot_joints_unknown", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(top='plot_joints = ["l_elbow"]\n'))], needles=["l_elbow"], post=nothing("out"))
case("study/set_bad_value", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(extra="[set.gait]\ntd = 5.0\n"))], needles=["gait.td"], post=nothing("out"))
case("study/set_unknown_section", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(extra="[set.physics]\ng = 9.81\n"))], needles=["physics"], post=nothing("out"))
case("study/set_duplicate_table", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(extra="[set.sim]\nsettle = 1.0\n"))], needles=["set.sim"], post=nothing("out"))
case("study/base_missing", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(base="no_such_base.toml"))], needles=["no_such_base.toml", "base"],
     post=nothing("out"))
case("study/base_is_itself", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(base="st.toml"))], needles=["base"], post=nothing("out"))
case("study/base_is_a_folder", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(base="bdir")), Dir("bdir")], needles=["bdir", "base"], post=nothing("out"))
case("study/base_bad_value", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(base="bad_base.toml")), W("bad_base.toml", "[gait]\ntd = 5.0\n")],
     needles=["bad_base.toml", "gait.td"], post=nothing("out"))
case("study/base_syntax_error", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(base="bad_base.toml")), W("bad_base.toml", "[gait]\nds = = 0.5\n")],
     needles=["bad_base.toml", "line 2"], post=nothing("out"))
case("study/base_unknown_key", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(base="bad_base.toml")), W("bad_base.toml", "[gait]\nfoo = 1\n")],
     needles=["bad_base.toml", "foo"], post=nothing("out"))
case("study/base_latin1", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", sweep_text(base="bad_base.toml")), W("bad_base.toml", b"# caf\xe9\n[gait]\n")],
     needles=["bad_base.toml", "line 1"], post=nothing("out"))
case("study/sweep_file_missing", ["sweep", "nope.toml", "-o", "out"], group=G, needles=["nope.toml"],
     post=nothing("out"))
case("study/sweep_file_is_a_folder", ["sweep", "sdir.toml", "-o", "out"], group=G, setup=[Dir("sdir.toml")],
     needles=["sdir.toml"], post=nothing("out"))
case("study/sweep_file_empty", ["sweep", "e.toml", "-o", "out"], group=G, setup=[W("e.toml", "")],
     needles=["e.toml", "axis"], post=nothing("out"))
case("study/sweep_file_garbage", ["sweep", "g.toml", "-o", "out"], group=G,
     setup=[W("g.toml", bytes(range(256)) * 4)], needles=["g.toml"], post=nothing("out"))
case("study/sweep_file_latin1", ["sweep", "l.toml", "-o", "out"], group=G,
     setup=[W("l.toml", ST.replace('name = "study_ab"', 'name = "caf\xe9"').encode("latin-1"))],
     needles=["l.toml", "line 1"], post=nothing("out"))
case("study/sweep_file_duplicate_key", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[W("st.toml", 'name = "a"\nname = "b"\n' + ST.split("\n", 1)[1])], needles=["name", "line 2"],
     post=nothing("out"))
case("study/sweep_no_file", ["sweep", "-o", "out"], group=G, needles=["sweep"], post=nothing("out"))
case("study/bad_sweep_keeps_existing_folder", ["sweep", "st.toml", "-o", "done"], group=G, timeout=90,
     setup=[W("good.toml", ST), Pre(["sweep", "good.toml", "-o", "done", "--jobs", "1"]),
            W("st.toml", sweep_text(values="[]"))], needles=["values"])
# --jobs and --shard
for v in ["0", "-1", "abc", "1.5", "18446744073709551616"]:
    case(f"study/jobs_{v}", ["sweep", "st.toml", "-o", "out", "--jobs", v], group=G,
         setup=[W("st.toml", ST)], needles=["--jobs"], absent=[CLAP_TIP], post=nothing("out"))
for name, v in [("3_of_2", "3/2"), ("a_of_b", "a/b"), ("0_of_0", "0/0"), ("minus1_of_2", "-1/2"),
                ("2_of_2", "2/2"), ("no_slash", "1"), ("no_count", "0/"), ("no_index", "/2"),
                ("three_parts", "0/2/3"), ("empty", ""), ("float", "0.5/2"), ("huge", "0/99999999999999999999")]:
    case(f"study/shard_{name}", ["sweep", "st.toml", "-o", "out", "--shard", v], group=G,
         setup=[W("st.toml", ST)], needles=["--shard"], absent=[CLAP_TIP], post=nothing("out"))

# --- 5. bounded work ------------------------------------------------------------------------
G = "limits"
LIM = ["limits."]
case("limits/dt_1e-300", ["run", "--set", "sim.dt=1e-300"], group=G, timeout=15, needles=LIM,
     post=nothing(*NO_OUT_RUN))
case("limits/dt_1e-8", ["run", "--set", "sim.dt=1e-8"], group=G, timeout=15, needles=LIM,
     post=nothing(*NO_OUT_RUN))
case("limits/dt_1e-6_duration_3600", ["run", "--set", "sim.dt=1e-6", "--set", "sim.duration=3600"], group=G,
     timeout=15, needles=LIM, post=nothing(*NO_OUT_RUN))
case("limits/dt_1e-6_duration_3600_file", ["run", "long.toml"], group=G, timeout=15,
     setup=[W("long.toml", "[sim]\ndt = 1e-6\nduration = 3600\n")], needles=LIM, post=nothing(*NO_OUT_RUN))
case("limits/duration_flag_3600", ["run", "--duration", "3600"], group=G, timeout=15, needles=LIM,
     post=nothing(*NO_OUT_RUN))
case("limits/duration_flag_3600_every_step", ["run", "--duration", "3600", "--every-step"], group=G, timeout=15,
     needles=LIM, post=nothing(*NO_OUT_RUN))
case("limits/duration_3600_log_bytes", ["run", "--duration", "3600", "--set", "limits.max_steps=1e8"], group=G,
     timeout=15, needles=LIM, post=nothing(*NO_OUT_RUN),
     note="with the step limit raised, the log (~1.4 MB per simulated second) is still too large")
# --rate has its own documented bound, (0, 1e5] Hz, checked before the plan.
case("limits/plan_rate_1e9", ["plan", "--rate", "1e9"], group=G, timeout=15, needles=["--rate", "100000"],
     post=nothing("plan.csv"))
# Within --rate's bound, the rows of a long plan still meet limits.max_steps.
case("limits/plan_rows_beyond_max_steps", ["plan", "--rate", "100000", "--set", "limits.max_steps=1000"], group=G,
     timeout=15, needles=LIM, post=nothing("plan.csv"))
case("limits/max_steps_lowered", ["run", *D, "--set", "limits.max_steps=100"], group=G, needles=["limits.max_steps"],
     post=nothing(*NO_OUT_RUN))
case("limits/max_steps_negative", ["run", *D, "--set", "limits.max_steps=-1"], group=G,
     needles=["limits.max_steps"], post=nothing(*NO_OUT_RUN))
case("limits/max_steps_wrong_type", ["run", *D, "--set", 'limits.max_steps="many"'], group=G,
     needles=["limits.max_steps"], post=nothing(*NO_OUT_RUN))
case("limits/unknown_limit", ["run", *D, "--set", "limits.max_cpu=1"], group=G, needles=["max_cpu"],
     post=nothing(*NO_OUT_RUN))
case("limits/sweep_case_dt_1e-8", ["sweep", "st.toml", "-o", "out", "--jobs", "1"], group=G, timeout=15,
     setup=[W("st.toml", sweep_text(sim="duration = 100.0\ndt = 1e-8"))], needles=LIM, post=nothing("out"),
     note="extrapolation: a sweep checks every case's work before running")

# --- 6. --set sets one key ------------------------------------------------------------------
G = "set"
case("set/value_with_newline", ["plan", "--set", "gait.ds=0.4\ntc = 0.8"], group=G, needles=["--set"],
     post=nothing("plan.csv"))
case("set/value_with_newline_adds_a_key", ["plan", "e.toml", "--set", "gait.ds=0.4\ntc = 0.8"], group=G,
     setup=[W("e.toml", "")], needles=["--set"], post=nothing("plan.csv"),
     note="on a file without tc the second line would silently set a second key")
case("set/value_with_header_adds_a_table", ["plan", "e.toml", "--set", "gait.ds=0.4\n[sim]\ndt = 0.001"], group=G,
     setup=[W("e.toml", "")], needles=["--set"], post=nothing("plan.csv"))
case("set/value_with_table_header", ["plan", "--set", "gait.ds=0.4\n[sim]\ndt = 0.001"], group=G,
     needles=["--set"], post=nothing("plan.csv"))
case("set/value_with_inline_header", ["plan", "--set", "gait.ds=0.4 [sim] dt=0.001"], group=G,
     needles=["gait.ds"], post=nothing("plan.csv"))
case("set/key_with_newline", ["plan", "--set", "gait\n[sim]\ndt=0.001"], group=G, needles=["--set"],
     post=nothing("plan.csv"))
case("set/key_is_table_header", ["plan", "--set", "[gait]ds=0.4"], group=G, needles=["--set"],
     post=nothing("plan.csv"))
case("set/run_value_with_newline", ["run", *D, "--set", "gait.ds=0.4\ntc = 0.8"], group=G, needles=["--set"],
     post=nothing(*NO_OUT_RUN))
case("set/no_equals", ["plan", "--set", "gait.ds"], group=G, needles=["--set"], post=nothing("plan.csv"))
case("set/empty_key", ["plan", "--set", "=0.4"], group=G, needles=["--set"], post=nothing("plan.csv"))
case("set/empty", ["plan", "--set", ""], group=G, needles=["--set"], post=nothing("plan.csv"))
case("set/trailing_dot", ["plan", "--set", "gait.=0.4"], group=G, needles=["--set"], post=nothing("plan.csv"))
case("set/three_parts", ["plan", "--set", "gait.ds.x=1"], group=G, needles=["--set"], post=nothing("plan.csv"))
case("set/nested_inline_key", ["plan", "--set", "servo.kp.knee=9000"], group=G, needles=["--set"],
     post=nothing("plan.csv"))
case("set/unknown_section", ["plan", "--set", "physics.g=9.81"], group=G, needles=["physics"],
     post=nothing("plan.csv"))
case("set/unknown_key", ["plan", "--set", "gait.speed=1"], group=G, needles=["speed", "--set"],
     post=nothing("plan.csv"))
case("set/bare_word_for_number", ["plan", "--set", "gait.ds=abc"], group=G, needles=["gait.ds"],
     post=nothing("plan.csv"))
case("set/empty_value", ["plan", "--set", "gait.ds="], group=G, needles=["gait.ds"], post=nothing("plan.csv"))
case("set/nan", ["plan", "--set", "gait.ds=nan"], group=G, needles=["gait.ds"], post=nothing("plan.csv"))
case("set/inf", ["plan", "--set", "gait.tc=inf"], group=G, needles=["gait.tc"], post=nothing("plan.csv"))
case("set/float_for_int", ["plan", "--set", "gait.steps=1e3"], group=G, needles=["gait.steps"],
     post=nothing("plan.csv"))
case("set/int_overflow", ["plan", "--set", "gait.steps=99999999999999999999"], group=G, needles=["gait.steps"],
     post=nothing("plan.csv"))
case("set/two_equals", ["plan", "--set", "gait.ds=0.4=5"], group=G, needles=["gait.ds"], post=nothing("plan.csv"))
case("set/last_wins_out_of_range", ["plan", "--set", "gait.ds=0.4", "--set", "gait.ds=9"], group=G,
     needles=["gait.ds", "--set"], post=nothing("plan.csv"))
case("set/out_of_range_names_set", ["plan", "--set", "gait.td=0"], group=G, needles=["gait.td", "--set"],
     post=nothing("plan.csv"))
case("set/negative_value_no_tip", ["plan", "--set", "gait.q_b=-2"], group=G, needles=["gait.q_b", "1.5"],
     absent=[CLAP_TIP], post=nothing("plan.csv"))
case("set/top_level_name_wrong_type", ["plan", "--set", "name=[1]"], group=G, needles=["name"],
     post=nothing("plan.csv"))
DOTTED = "# dotted keys at the top\ngait.ds = 0.45\nsim.settle = 1.0\n"
case("set/dotted_file_run", ["run", "dotted.toml", *D, "--set", "gait.ds=0.4"], exit=0, group=G,
     setup=[W("dotted.toml", DOTTED)],
     post=[SummaryJson("summary.json", overrides=lambda o: o == ["gait.ds=0.4"])])
case("set/dotted_file_plan", ["plan", "dotted.toml", "--set", "gait.ds=0.4"], exit=0, group=G,
     setup=[W("dotted.toml", DOTTED)],
     post=[SameAsRef("plan.csv", ["plan", "--set", "gait.ds=0.4"], "plan.csv")])
case("set/dotted_file_other_section", ["plan", "dotted.toml", "--set", "sim.settle=2.0", "--set", "gait.ds=0.4"],
     exit=0, group=G, setup=[W("dotted.toml", DOTTED)],
     post=[SameAsRef("plan.csv", ["plan", "--set", "gait.ds=0.4"], "plan.csv")])
case("set/header_with_comment", ["plan", "h.toml", "--set", "gait.ds=0.4"], exit=0, group=G,
     setup=[W("h.toml", "[gait] # the walk\nds = 0.45\n")],
     post=[SameAsRef("plan.csv", ["plan", "--set", "gait.ds=0.4"], "plan.csv")])
case("set/header_inside_multiline_string", ["plan", "m.toml", "--set", "gait.ds=0.4"], exit=0, group=G,
     setup=[W("m.toml", 'description = """\n[gait]\nnot a table\n"""\n\n[gait]\nds = 0.45\n')],
     post=[SameAsRef("plan.csv", ["plan", "--set", "gait.ds=0.4"], "plan.csv")])
case("set/header_inside_multiline_string_insert", ["plan", "m.toml", "--set", "gait.ds=0.4"], exit=0, group=G,
     setup=[W("m.toml", 'description = """\n[gait]\nnot a table\n"""\n\n[gait]\ntc = 0.9\n')],
     post=[SameAsRef("plan.csv", ["plan", "--set", "gait.ds=0.4"], "plan.csv")],
     note="the key is new to [gait]: it must go into the real table, not the string's fake header")
case("set/key_in_subtable_not_taken", ["plan", "p.toml", "--set", "terrain.z0=0.05"], group=G,
     setup=[W("p.toml", "[terrain]\nkind = \"flat\"\n\n[[terrain.patch]]\nx_min = 2.0\nx_max = 2.1\nz0 = 0.0\n")],
     needles=["z0"], post=nothing("plan.csv"),
     note="terrain.z0 is no key: the patch's z0 line must not be taken for it")
LINE_FILE = "# line 1\n[gait]\nds = 0.5\n\n[sim]\ndt = 5.0\n"
case("set/line_number_after_insert", ["plan", "lines.toml", "--set", "gait.tc=0.9"], group=G,
     setup=[W("lines.toml", LINE_FILE)], needles=["line 6", "sim.dt", "lines.toml"], post=nothing("plan.csv"))
case("set/line_number_after_two_inserts", ["plan", "lines.toml", "--set", "gait.tc=0.9", "--set", "gait.td=0.2"],
     group=G, setup=[W("lines.toml", LINE_FILE)], needles=["line 6", "sim.dt"], post=nothing("plan.csv"))
case("set/line_number_type_error", ["plan", "lines.toml", "--set", "gait.tc=0.9"], group=G,
     setup=[W("lines.toml", LINE_FILE.replace("dt = 5.0", 'dt = "fast"'))], needles=["line 6", "sim.dt"],
     post=nothing("plan.csv"))
case("set/line_number_unknown_key", ["plan", "lines.toml", "--set", "gait.tc=0.9"], group=G,
     setup=[W("lines.toml", LINE_FILE.replace("dt = 5.0", "dtt = 0.001"))], needles=["line 6", "dtt"],
     post=nothing("plan.csv"))
case("set/line_number_new_section_above", ["plan", "lines.toml", "--set", "search.method=refined"], group=G,
     setup=[W("lines.toml", LINE_FILE)], needles=["line 6", "sim.dt"], post=nothing("plan.csv"))

# --- 7. specific messages -------------------------------------------------------------------
G = "messages"
case("msg/duplicate_gait_table", ["plan", "dup.toml"], group=G,
     setup=[W("dup.toml", "[gait]\nds = 0.5\n\n[gait]\ntc = 0.9\n")], needles=["gait", "line 4", "dup.toml"],
     post=nothing("plan.csv"))
case("msg/duplicate_key_in_table", ["plan", "dup.toml"], group=G,
     setup=[W("dup.toml", "[gait]\nds = 0.5\nds = 0.4\n")], needles=["ds", "line 3", "dup.toml"],
     post=nothing("plan.csv"))
case("msg/dotted_then_table", ["plan", "dup.toml"], group=G,
     setup=[W("dup.toml", "gait.ds = 0.45\n\n[gait]\ntc = 0.9\n")], needles=["gait", "line 3"],
     post=nothing("plan.csv"))
case("msg/latin1_comment", ["plan", "l1.toml"], group=G, setup=[W("l1.toml", b"[gait]\nds = 0.5\n# caf\xe9\n")],
     needles=["l1.toml", "line 3"], post=nothing("plan.csv"))
case("msg/latin1_string", ["plan", "l1.toml"], group=G, setup=[W("l1.toml", b'# comment\n\nname = "caf\xe9"\n[gait]\n')],
     needles=["l1.toml", "line 3"], post=nothing("plan.csv"))
case("msg/latin1_run", ["run", "l1.toml", *D], group=G, setup=[W("l1.toml", b"# \xff\n")],
     needles=["l1.toml", "line 1"], post=nothing(*NO_OUT_RUN))
case("msg/duration_minus_1", ["run", "--duration", "-1"], group=G, needles=["--duration"], absent=[CLAP_TIP],
     post=nothing(*NO_OUT_RUN))
case("msg/rate_minus_5", ["plan", "--rate", "-5"], group=G, needles=["--rate"], absent=[CLAP_TIP],
     post=nothing("plan.csv"))
case("msg/jobs_minus_1", ["sweep", "st.toml", "--jobs", "-1"], group=G, setup=[W("st.toml", ST)],
     needles=["--jobs"], absent=[CLAP_TIP], post=nothing("sweep-out"))
case("msg/duration_minus_0", ["run", "--duration", "-0"], group=G, needles=["--duration"], absent=[CLAP_TIP],
     post=nothing(*NO_OUT_RUN))
case("msg/duration_minus_1e3", ["run", "--duration", "-1e3"], group=G, needles=["--duration"], absent=[CLAP_TIP],
     post=nothing(*NO_OUT_RUN))
TRIANGLE = link_inertia("l_shin", ixx=1, iyy=1, izz=3)
case("msg/urdf_triangle_model", ["model", "bad.urdf"], group=G, setup=[Urdf("bad.urdf", [TRIANGLE])],
     needles=["l_shin", "inertia", "bad.urdf"])
case("msg/urdf_triangle_thigh_model", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("l_thigh", izz=0.05)])], needles=["l_thigh", "inertia"])
case("msg/urdf_triangle_trunk_model", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("trunk", izz=3.5)])], needles=["trunk", "inertia"])
case("msg/urdf_triangle_run", ["run", "s.toml", *D], group=G,
     setup=[Urdf("bad.urdf", [TRIANGLE]), W("s.toml", '[robot]\nurdf = "bad.urdf"\n')],
     needles=["l_shin", "inertia", "bad.urdf"], post=nothing(*NO_OUT_RUN))
case("msg/urdf_triangle_plan", ["plan", "s.toml"], group=G,
     setup=[Urdf("bad.urdf", [TRIANGLE]), W("s.toml", '[robot]\nurdf = "bad.urdf"\n')],
     needles=["l_shin", "inertia", "bad.urdf"], post=nothing("plan.csv"))
case("msg/urdf_triangle_sweep", ["sweep", "st.toml", "-o", "out"], group=G,
     setup=[Urdf("bad.urdf", [TRIANGLE]), W("st.toml", sweep_text(extra='[set.robot]\nurdf = "bad.urdf"\n'))],
     needles=["l_shin", "inertia"], post=nothing("out"),
     note="a sweep checks every case before running: a bad robot fails the sweep, not its cases")
case("msg/urdf_not_positive_definite_model", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("r_shin", ixx=-0.08)])], needles=["r_shin", "inertia"])
case("msg/urdf_not_positive_definite_offdiag", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("r_thigh", ixy=5)])], needles=["r_thigh", "inertia"])
case("msg/urdf_not_positive_definite_run", ["run", "s.toml", *D], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("r_shin", ixx=-0.08)]), W("s.toml", '[robot]\nurdf = "bad.urdf"\n')],
     needles=["r_shin", "inertia"], post=nothing(*NO_OUT_RUN))
case("msg/urdf_inertia_nan", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("l_foot", iyy="nan")])], needles=["l_foot", "inertia"])
case("msg/urdf_inertia_inf", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("l_foot", izz="inf")])], needles=["l_foot", "inertia"])
case("msg/urdf_mass_negative", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("l_shin", mass=-5.7)])], needles=["l_shin", "mass"])
case("msg/urdf_mass_zero", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("l_shin", mass=0)])], needles=["l_shin", "mass"])
case("msg/urdf_mass_nan", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [link_inertia("l_shin", mass="nan")])], needles=["l_shin", "mass"])
case("msg/urdf_missing_joint", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [('name="l_knee"', 'name="knee_l"')])], needles=["l_knee", "bad.urdf"])
case("msg/urdf_sphere_radius_zero", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [('<sphere radius="0.02"/>', '<sphere radius="0"/>')])], needles=["l_foot"])
case("msg/urdf_two_sole_spheres", ["model", "bad.urdf"], group=G,
     setup=[Urdf("bad.urdf", [lambda t: re.sub(r'<collision name="l_sole_heel_(left|right)">.*?</collision>', "", t,
                                               flags=re.S)])],
     needles=["l_foot"])
case("msg/urdf_garbage", ["model", "g.urdf"], group=G, setup=[W("g.urdf", bytes(range(256)))], needles=["g.urdf"])
case("msg/urdf_empty", ["model", "e.urdf"], group=G, setup=[W("e.urdf", "")], needles=["e.urdf"])
case("msg/urdf_missing", ["model", "nope.urdf"], group=G, needles=["nope.urdf"])
case("msg/urdf_is_a_folder", ["model", "udir.urdf"], group=G, setup=[Dir("udir.urdf")], needles=["udir.urdf"])
case("msg/urdf_latin1", ["model", "l.urdf"], group=G,
     setup=[Urdf("l.urdf", raw=URDF_SRC.read_bytes().replace(b"<robot ", b"<!-- caf\xe9 -->\n<robot ", 1))],
     needles=["l.urdf"])
case("msg/urdf_truncated", ["model", "t.urdf"], group=G,
     setup=[Urdf("t.urdf", raw=URDF_SRC.read_bytes()[:5000])], needles=["t.urdf"])
case("msg/scenario_urdf_missing", ["plan", "s.toml"], group=G, setup=[W("s.toml", '[robot]\nurdf = "nope.urdf"\n')],
     needles=["nope.urdf"], post=nothing("plan.csv"))
case("msg/scenario_urdf_not_relative_to_cwd", ["plan", "sub/s.toml"], group=G,
     setup=[Urdf("robot.urdf"), W("sub/s.toml", '[robot]\nurdf = "robot.urdf"\n')],
     needles=["robot.urdf"], post=nothing("plan.csv"))
case("msg/scenario_urdf_wrong_type", ["plan", "s.toml"], group=G, setup=[W("s.toml", "[robot]\nurdf = 5\n")],
     needles=["robot.urdf", "line 2"], post=nothing("plan.csv"))

# --- scenario files -------------------------------------------------------------------------
G = "scenario_files"
case("file/missing", ["plan", "nope.toml"], group=G, needles=["nope.toml"], post=nothing("plan.csv"))
case("file/missing_run", ["run", "nope.toml", *D], group=G, needles=["nope.toml"], post=nothing(*NO_OUT_RUN))
case("file/is_a_folder", ["plan", "adir.toml"], group=G, setup=[Dir("adir.toml")], needles=["adir.toml"],
     post=nothing("plan.csv"))
case("file/dangling_symlink", ["plan", "dl.toml"], group=G, setup=[Link("dl.toml", "gone.toml")],
     needles=["dl.toml"], post=nothing("plan.csv"))
case("file/unreadable", ["plan", "secret.toml"], group=G, nonroot=True,
     setup=[W("secret.toml", "[gait]\n", mode=0o000)], needles=["secret.toml"], post=nothing("plan.csv"))
case("file/unreadable_as_root_too", ["plan", "/proc/self/mem"], group=G, needles=["/proc/self/mem"],
     post=nothing("plan.csv"), note="reading /proc/self/mem from offset 0 fails (EIO) even for root")
case("file/binary_garbage", ["plan", "garbage.toml"], group=G, setup=[W("garbage.toml", bytes(range(256)) * 8)],
     needles=["garbage.toml"], post=nothing("plan.csv"))
case("file/nul_in_comment", ["plan", "nul.toml"], group=G, setup=[W("nul.toml", b"[gait]\n# a\x00b\n")],
     needles=["nul.toml", "line 2"], post=nothing("plan.csv"))
case("file/utf16", ["plan", "u16.toml"], group=G, setup=[W("u16.toml", "[gait]\nds = 0.4\n".encode("utf-16"))],
     needles=["u16.toml"], post=nothing("plan.csv"))
case("file/syntax_error", ["plan", "syn.toml"], group=G, setup=[W("syn.toml", "[gait]\nds = = 0.4\n")],
     needles=["syn.toml", "line 2"], post=nothing("plan.csv"))
case("file/unclosed_table", ["plan", "syn.toml"], group=G, setup=[W("syn.toml", "[gait\nds = 0.4\n")],
     needles=["syn.toml", "line 1"], post=nothing("plan.csv"))
case("file/unknown_top_key", ["plan", "s.toml"], group=G, setup=[W("s.toml", "speed = 1.0\n")],
     needles=["speed", "line 1"], post=nothing("plan.csv"))
case("file/unknown_section", ["plan", "s.toml"], group=G, setup=[W("s.toml", "[physics]\ng = 9.81\n")],
     needles=["physics", "line 1"], post=nothing("plan.csv"))
case("file/unknown_key_in_gait", ["plan", "s.toml"], group=G, setup=[W("s.toml", "[gait]\nds = 0.5\ntdd = 0.2\n")],
     needles=["tdd", "line 3"], post=nothing("plan.csv"))
case("file/unknown_robot_key", ["plan", "s.toml"], group=G, setup=[W("s.toml", '[robot]\nsdf = "x.sdf"\n')],
     needles=["sdf", "line 2"], post=nothing("plan.csv"))
case("file/name_wrong_type", ["plan", "s.toml"], group=G, setup=[W("s.toml", "name = 5\n")],
     needles=["name", "line 1"], post=nothing("plan.csv"))
case("file/description_wrong_type", ["plan", "s.toml"], group=G, setup=[W("s.toml", "description = [1]\n")],
     needles=["description", "line 1"], post=nothing("plan.csv"))
case("file/section_as_value", ["plan", "s.toml"], group=G, setup=[W("s.toml", "gait = 5\n")],
     needles=["gait", "line 1"], post=nothing("plan.csv"))
case("file/value_as_table", ["plan", "s.toml"], group=G, setup=[W("s.toml", "[gait]\n[gait.ds]\nx = 1\n")],
     needles=["ds", "line 2"], post=nothing("plan.csv"))
case("file/section_array_of_tables", ["plan", "s.toml"], group=G, setup=[W("s.toml", "[[gait]]\nds = 0.5\n")],
     needles=["gait", "line 1"], post=nothing("plan.csv"))
case("file/run_bad_writes_nothing", ["run", "s.toml", *D], group=G, setup=[W("s.toml", "[gait]\ntd = 2.0\n")],
     needles=["gait.td", "line 2", "s.toml"], post=nothing(*NO_OUT_RUN))
case("file/two_scenarios", ["plan", "a.toml", "b.toml"], group=G, setup=[W("a.toml", ""), W("b.toml", "")],
     post=nothing("plan.csv"))

# wrong types (line 2 of s.toml)
for key, val, needle in [
    ("gait.ds", '"0.5"', "gait.ds"), ("gait.ds", "true", "gait.ds"), ("gait.ds", "[0.5]", "gait.ds"),
    ("gait.ds", "{ v = 1 }", "gait.ds"), ("gait.ds", "1979-05-27", "gait.ds"),
    ("gait.steps", "3.5", "gait.steps"), ("gait.steps", '"10"', "gait.steps"), ("gait.steps", "1e3", "gait.steps"),
    ("gait.hip_height", "1", "gait.hip_height"), ("sim.engine", '["tree"]', "sim.engine"),
    ("control.stabilizer", "1", "control.stabilizer"), ("control.foot_placement", '"yes"', "control.foot_placement"),
    ("control.landing_height", "0", "control.landing_height"), ("control.pivot_guard", '"no"', "control.pivot_guard"),
    ("control.feedforward", "1.0", "control.feedforward"), ("servo.kp", "5", "servo.kp"),
    ("servo.kp", "{ knee = \"stiff\" }", "servo.kp.knee"), ("terrain.patch", "5", "terrain.patch"),
    ("contact.law", "1", "contact.law"), ("output.peak_window_s", '"10ms"', "output.peak_window_s"),
]:
    sec, k = key.split(".")
    kind = {'"': "str_", "[": "arr_", "{": "tbl_"}.get(val[0], "")
    slug = kind + (re.sub(r"[^a-z0-9.]+", "_", val.lower()).strip("_") or "x")
    case(f"type/{key}={slug}", ["plan", "s.toml"], group="types", setup=[W("s.toml", f"[{sec}]\n{k} = {val}\n")],
         needles=[needle, "line 2", "s.toml"], post=nothing("plan.csv"))

# --- every scenario key out of range on both sides --------------------------------------------
# (key, value, extra lines before it in the same section, needles beyond key / line / file)
RANGES = [
    ("gait.steps", "2", "", []), ("gait.steps", "1001", "", ["1000"]), ("gait.steps", "-1", "", []),
    ("gait.steps", "0", 'start_stance = "apart"\n', []),
    ("gait.steps", "9223372036854775807", "", ["1000"]), ("gait.steps", "-9223372036854775808", "", []),
    ("gait.steps", "99999999999999999999", "", []),
    ("gait.ds", "-0.1", "", []), ("gait.ds", "2.0", "", []), ("gait.ds", "1e400", "", []),
    ("gait.tc", "0", "", []), ("gait.tc", "10.5", "", ["10"]), ("gait.tc", "-0.9", "", []),
    ("gait.td", "0", "", []), ("gait.td", "0.9", "", ["0.9"]),
    ("gait.tm", "0.18", "", ["0.18"]), ("gait.tm", "0.95", "", ["0.9"]),
    ("gait.q_b", "-1.5", "", ["1.5"]), ("gait.q_b", "1.6", "", ["1.5"]),
    ("gait.q_f", "-1.6", "", ["1.5"]), ("gait.q_f", "1.5", "", ["1.5"]),
    ("gait.l_ao", "0", "", []), ("gait.l_ao", "1.0", "", []),
    ("gait.h_ao", "0.05", "", []), ("gait.h_ao", "2.0", "", []),
    ("gait.h_ao", "0", 'apex = "sole_clearance"\n', []), ("gait.h_ao", "1.5", 'apex = "sole_clearance"\n', []),
    ("gait.h_hmax", "0.1", "", []), ("gait.h_hmax", "2.0", "", []),
    ("gait.h_hmin", "0.84", "", ["0.83"]), ("gait.h_hmin", "0.1", "", []),
    ("gait.step_width", "-0.1", "", []), ("gait.step_width", "1.1", "", []),
    ("gait.hip_height", '"middle"', "", ["fixed"]), ("gait.start_stance", '"sideways"', "", ["together"]),
    ("gait.apex", '"toe"', "", ["ankle"]), ("gait.pivot", '"free"', "", ["splined"]),
    ("gait.foot_angle", '"bent"', "", ["paper"]),
    ("search.method", '"random"', "", ["refined"]), ("search.family", '"cosine"', "", ["paper"]),
    ("search.resolution", "1e-5", "", []), ("search.resolution", "0.6", "", []), ("search.resolution", "0", "", []),
    ("search.x_sd", "0", "x_ed = 0.18\ny_sd = 0.055\ny_ed = 0.065\n", []),
    ("search.x_sd", "0.25", "x_ed = 0.18\ny_sd = 0.055\ny_ed = 0.065\n", ["0.25"]),
    ("search.x_ed", "0.3", "x_sd = 0.165\ny_sd = 0.055\ny_ed = 0.065\n", ["0.25"]),
    ("search.y_sd", "0", "x_sd = 0.165\nx_ed = 0.18\ny_ed = 0.065\n", []),
    ("search.y_sd", "0.09", "x_sd = 0.165\nx_ed = 0.18\ny_ed = 0.065\n", ["0.09"]),
    ("search.y_ed", "-0.01", "x_sd = 0.165\nx_ed = 0.18\ny_sd = 0.055\n", []),
    ("search.y_ed", "0.1", "x_sd = 0.165\nx_ed = 0.18\ny_sd = 0.055\n", ["0.09"]),
    ("search.y_ms", "0.09", 'family = "lateral_mid_knot"\nx_sd = 0.165\nx_ed = 0.18\ny_sd = 0.055\ny_ed = 0.065\n', ["0.09"]),
    ("search.y_ms", "-0.1", 'family = "lateral_mid_knot"\nx_sd = 0.165\nx_ed = 0.18\ny_sd = 0.055\ny_ed = 0.065\n', ["0.09"]),
    ("search.y_ms", "0.01", "", ["lateral_mid_knot"]),
    ("terrain.kind", '"moon"', "", ["flat"]),
    ("terrain.left_slope", "0.8", 'kind = "slopes"\n', []), ("terrain.left_slope", "-0.8", 'kind = "slopes"\n', []),
    ("terrain.right_slope", "0.8", 'kind = "slopes"\n', []), ("terrain.right_slope", "-0.8", 'kind = "slopes"\n', []),
    ("terrain.patch_length", "0", 'kind = "slopes"\n', []), ("terrain.patch_length", "1.5", 'kind = "slopes"\n', []),
    ("terrain.x_start", "nan", 'kind = "stairs"\n', []), ("terrain.x_start", "inf", 'kind = "stairs"\n', []),
    ("terrain.tread", "0", 'kind = "stairs"\n', []), ("terrain.tread", "6", 'kind = "stairs"\n', ["5"]),
    ("terrain.rise", "-0.6", 'kind = "stairs"\n', ["0.5"]), ("terrain.rise", "0.6", 'kind = "stairs"\n', ["0.5"]),
    ("terrain.count", "0", 'kind = "stairs"\n', []), ("terrain.count", "1001", 'kind = "stairs"\n', ["1000"]),
    ("terrain.count", "9223372036854775807", 'kind = "stairs"\n', ["1000"]),
    ("contact.law", '"coulomb"', "", ["hertz"]),
    ("contact.e_m", "0", "", []), ("contact.e_m", "2e12", "", []), ("contact.e_m", "-1", "", []),
    ("contact.cr", "-0.1", "", []), ("contact.cr", "1.5", "", []),
    ("contact.v_t", "0", "", []), ("contact.v_t", "101", "", ["100"]),
    ("contact.mu", "0", "", []), ("contact.mu", "11", "", ["10"]),
    ("contact.k_f", "0", 'law = "spring_damper"\n', []), ("contact.k_f", "2e10", 'law = "spring_damper"\n', []),
    ("contact.d_f", "-1", 'law = "spring_damper"\n', []), ("contact.d_f", "2e8", 'law = "spring_damper"\n', []),
    ("sim.dt", "0", "", []), ("sim.dt", "-1", "", []), ("sim.dt", "0.02", "", ["0.01"]),
    ("sim.servo", '"fast"', "", ["implicit"]), ("sim.effort_limit", '"ignore"', "", ["report"]),
    ("sim.servo_target", '"jump"', "", ["ramp"]), ("sim.engine", '"physx"', "", ["rapier"]),
    ("sim.settle", "-1", "", []), ("sim.settle", "601", "", ["600"]),
    ("sim.duration", "0", "", []), ("sim.duration", "-5", "", []), ("sim.duration", "3601", "", ["3600"]),
    ("control.rate_hz", "5", "", ["10"]), ("control.rate_hz", "3000", "", ["2000"]),
    ("control.k_dcm", "-1", "", []), ("control.k_dcm", "21", "", ["20"]),
    ("control.k_zmp", "-1", "", []), ("control.k_zmp", "201", "", ["200"]),
    ("control.clearance", "-0.1", "", []), ("control.clearance", "0.2", "", ["0.1"]),
    ("control.k_com", "-1", "", []), ("control.k_com", "101", "", ["100"]),
    ("control.leak_time", "0", "", []), ("control.leak_time", "1001", "", ["1000"]),
    ("control.max_offset", "-0.1", "", []), ("control.max_offset", "0.4", "", ["0.3"]),
    ("control.k_att", "-11", "", ["10"]), ("control.k_att", "11", "", ["10"]),
    ("control.zmp_inset", "-0.1", "", []), ("control.zmp_inset", "0.2", "", ["0.1"]),
    ("control.rate_feed", "-0.1", "", []), ("control.rate_feed", "1.1", "", []),
    ("output.log_rate_hz", "0", "", []), ("output.log_rate_hz", "3000", "", ["2000"]),
    ("output.peak_window_s", "0.0001", "", ["0.0005"]), ("output.peak_window_s", "2", "", []),
    ("limits.max_steps", "0", "", []), ("limits.max_log_bytes", "-1", "", []),
    ("limits.max_memory_bytes", '"lots"', "", []),
]
for key, val, pre, extra in RANGES:
    sec, k = key.split(".")
    slug = re.sub(r"[^a-z0-9.+-]+", "_", val.lower()).strip("_")
    name = f"range/{key}={slug}" + ("_" + re.sub(r"[^a-z]+", "_", pre.split("=")[0]).strip("_") if pre else "")
    line = 2 + pre.count("\n")
    case(name, ["plan", "s.toml"], group="ranges", setup=[W("s.toml", f"[{sec}]\n{pre}{k} = {val}\n")],
         needles=[key, f"line {line}", "s.toml", *extra], post=nothing("plan.csv"))
case("range/search.fixed_hip_incomplete", ["plan", "s.toml"], group="ranges",
     setup=[W("s.toml", "[search]\nx_sd = 0.165\nx_ed = 0.18\ny_ed = 0.065\n")],
     needles=["search.y_sd", "s.toml"], post=nothing("plan.csv"))
# servo gains
for table, joint, val, extra in [
    ("kp", "knee", "-1", []), ("kp", "knee", "2e6", []), ("kp", "hip_yaw", "-1", []),
    ("kp", "ankle_roll", "2e6", []), ("kd", "knee", "-1", []), ("kd", "knee", "1e6", ["2 I / dt"]),
    ("kd", "hip_pitch", "1e6", []), ("kd", "ankle_pitch", "-0.5", []), ("kp", "knee", "nan", []),
    ("kp", "toe", "1.0", []),
]:
    case(f"range/servo.{table}.{joint}={val}", ["plan", "s.toml"], group="ranges",
         setup=[W("s.toml", f"[servo]\n{table} = {{ {joint} = {val} }}\n")],
         needles=[f"servo.{table}.{joint}" if joint != "toe" else "toe", "line 2", "s.toml"],
         post=nothing("plan.csv"))
# terrain patches
for what, body, needle in [
    ("x_max_below_x_min", "x_min = 1.0\nx_max = 0.5\nz0 = 0.0\n", "x_max"),
    ("y_max_below_y_min", "x_min = 1.0\nx_max = 1.5\ny_min = 0.5\ny_max = 0.1\nz0 = 0.0\n", "y_max"),
    ("z0_too_high", "x_min = 1.0\nx_max = 1.5\nz0 = 1.5\n", "z0"),
    ("z0_too_low", "x_min = 1.0\nx_max = 1.5\nz0 = -1.5\n", "z0"),
    ("slope_too_steep", "x_min = 1.0\nx_max = 1.5\nz0 = 0.0\nslope = 0.8\n", "slope"),
    ("x_min_nan", "x_min = nan\nx_max = 1.5\nz0 = 0.0\n", ("x_min = nan", "patch[0].x_min")),
    ("x_ref_inf", "x_min = 1.0\nx_max = 1.5\nz0 = 0.0\nx_ref = inf\n", "x_ref"),
    ("x_max_missing", "x_min = 1.0\nz0 = 0.0\n", "x_max"),
    ("z0_missing", "x_min = 1.0\nx_max = 1.5\n", "z0"),
    ("unknown_key", "x_min = 1.0\nx_max = 1.5\nz0 = 0.0\nheight = 1\n", "height"),
]:
    case(f"range/terrain.patch_{what}", ["plan", "s.toml"], group="ranges",
         setup=[W("s.toml", f"[terrain]\nkind = \"flat\"\n\n[[terrain.patch]]\n{body}")],
         needles=[needle, "s.toml", "line 4" if "missing" in what else "terrain.patch"], post=nothing("plan.csv"))
# NaN / inf in TOML
for key, val in [("gait.ds", "nan"), ("gait.tc", "inf"), ("gait.q_b", "-inf"), ("gait.h_ao", "+inf"),
                 ("contact.e_m", "nan"), ("contact.mu", "inf"), ("sim.dt", "nan"), ("sim.dt", "inf"),
                 ("sim.settle", "inf"), ("sim.duration", "nan"), ("control.k_att", "nan"),
                 ("output.peak_window_s", "nan"), ("search.resolution", "nan"), ("control.leak_time", "inf"),
                 ("contact.cr", "-nan")]:
    sec, k = key.split(".")
    case(f"nan/{key}={val}", ["plan", "s.toml"], group="nan_inf", setup=[W("s.toml", f"[{sec}]\n{k} = {val}\n")],
         needles=[key, "line 2", "s.toml"], post=nothing("plan.csv"))
# a few out-of-range values through run (must write nothing) and through --set
for key, val in [("gait.td", "2.0"), ("sim.dt", "0.02"), ("contact.cr", "1.5"), ("control.rate_hz", "5"),
                 ("output.log_rate_hz", "3000"), ("sim.engine", '"physx"')]:
    case(f"range_run/{key}={val}", ["run", *D, "--set", f"{key}={val}"], group="ranges",
         setup=[W("run.mcap", "old log")], needles=[key, "--set"], post=nothing("summary.json"))

# --- CLI flags ------------------------------------------------------------------------------
G = "cli"
case("cli/no_subcommand", [], group=G, error_line=False,
     note="clap prints the help (no `error:` line) for a missing subcommand: accepted as it is")
case("cli/unknown_subcommand", ["walk"], group=G, needles=["walk"])
case("cli/run_unknown_flag", ["run", "--bogus"], group=G, needles=["--bogus"], post=nothing(*NO_OUT_RUN))
case("cli/run_two_scenarios", ["run", "a.toml", "b.toml"], group=G, setup=[W("a.toml", ""), W("b.toml", "")],
     post=nothing(*NO_OUT_RUN))
case("cli/run_o_without_value", ["run", "-o"], group=G, needles=["-o"], post=nothing(*NO_OUT_RUN))
case("cli/run_set_without_value", ["run", "--set"], group=G, needles=["--set"], post=nothing(*NO_OUT_RUN))
for v in ["abc", "nan", "inf", "-inf", "0", "1e999", "", "0x10"]:
    case(f"cli/run_duration_{v or 'empty'}", ["run", "--duration", v], group=G, needles=["--duration"],
         absent=[CLAP_TIP], post=nothing(*NO_OUT_RUN))
case("cli/run_duration_without_value", ["run", "--duration"], group=G, needles=["--duration"],
     post=nothing(*NO_OUT_RUN))
for v in ["0", "abc", "nan", "inf", "-inf", "", "1e999"]:
    case(f"cli/plan_rate_{v or 'empty'}", ["plan", "--rate", v], group=G, needles=["--rate"], absent=[CLAP_TIP],
         post=nothing("plan.csv"))
case("cli/plan_plot_without_value", ["plan", "--plot"], group=G, needles=["--plot"], post=nothing("plan.csv"))
case("cli/plan_unknown_flag", ["plan", "--every-step"], group=G, needles=["--every-step"], post=nothing("plan.csv"))
case("cli/scenario_without_flag", ["scenario"], group=G, needles=["--print-default"])
case("cli/scenario_extra_arg", ["scenario", "--print-default", "x.toml"], group=G)
case("cli/model_two_files", ["model", "a.urdf", "b.urdf"], group=G)
case("cli/bench_only_bogus", ["bench", "--only", "bogus"], group=G, needles=["--only"], post=nothing("target"))
case("cli/bench_repeats_minus_1", ["bench", "--repeats", "-1"], group=G, needles=["--repeats"], absent=[CLAP_TIP],
     post=nothing("target"))
case("cli/bench_repeats_abc", ["bench", "--repeats", "abc"], group=G, needles=["--repeats"], post=nothing("target"))
case("cli/bench_repeats_0", ["bench", "--repeats", "0", "--only", "plan"], group=G, needles=["--repeats"],
     timeout=60, post=nothing("target"), note="extrapolation: a repeat count of 0 is refused, not raised to 1")
case("cli/bench_jobs_0", ["bench", "--jobs", "0", "--only", "plan"], group=G, needles=["--jobs"], timeout=60,
     post=nothing("target"), note="extrapolation: as `sweep --jobs 0`")
case("cli/bench_jobs_minus_1", ["bench", "--jobs", "-1"], group=G, needles=["--jobs"], absent=[CLAP_TIP],
     post=nothing("target"))
case("cli/bench_studies_missing", ["bench", "--studies", "nodir", "--only", "studies"], group=G, timeout=60,
     needles=["nodir"], post=nothing("target"))
case("cli/sweep_merge_with_file_arg", ["sweep", "st.toml", "merge", "a"], group=G, setup=[W("st.toml", ST)],
     post=nothing("sweep-out"))


# ============================================================================================
# Main
# ============================================================================================


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", help="the gaitlab binary to test")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", help="run only cases whose name contains this")
    ap.add_argument("--report", help="write a Markdown report here")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    ap.add_argument("--keep", action="store_true", help="keep every case's temporary folder")
    ap.add_argument("--verbose", action="store_true", help="print clean cases too")
    args = ap.parse_args()

    names = [c.name for c in CASES]
    dups = {n for n in names if names.count(n) > 1}
    if dups:
        print(f"battery bug: duplicate case names {sorted(dups)}", file=sys.stderr)
        return 2
    cases = [c for c in CASES if not args.only or args.only in c.name]
    if args.list:
        for c in cases:
            flags = (" [root]" if c.root else "") + (" [non-root]" if c.nonroot else "")
            print(f"{c.name}  (exit {'/'.join(map(str, c.codes))}){flags}")
        print(f"{len(cases)} cases")
        return 0
    if not args.bin:
        ap.error("--bin is required")
    binary = str(Path(args.bin).resolve())
    if not os.access(binary, os.X_OK):
        ap.error(f"{binary}: not an executable")
    if args.jobs < 1:
        ap.error("--jobs must be at least 1")

    run_list, skipped = [], []
    for c in cases:
        if c.root and not IS_ROOT:
            skipped.append((c, "needs root (mknod)"))
        elif c.nonroot and IS_ROOT:
            skipped.append((c, "meaningless as root (permissions do not stop root)"))
        else:
            run_list.append(c)
    for c, why in skipped:
        print(f"skipped: {c.name}: {why}")

    base = Path(tempfile.mkdtemp(prefix="gaitlab-battery-"))
    results: list[Result] = []
    lock = threading.Lock()
    t0 = time.monotonic()

    def one(c: Case) -> Result:
        try:
            r = run_case(c, binary, base, args.keep)
        except Exception as e:  # a battery bug must not pass for a result of the binary
            r = Result(c, "battery-error", None, "", [f"{type(e).__name__}: {e}"], 0.0)
        with lock:
            if r.cls != "clean" or args.verbose:
                print(line_of(r), flush=True)
        return r

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        results = list(ex.map(one, run_list))
    if not args.keep:
        _rmtree(base)
    else:
        print(f"case folders kept in {base}")

    counts = {k: 0 for k in CLASSES}
    for r in results:
        counts[r.cls] = counts.get(r.cls, 0) + 1
    print()
    print(f"{len(results)} cases in {time.monotonic() - t0:.0f} s ({len(skipped)} skipped): "
          + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if args.report:
        write_report(Path(args.report), binary, results, skipped, counts)
    bad = [r for r in results if r.cls != "clean"]
    return 0 if not bad else 1


def line_of(r: Result) -> str:
    err = r.stderr.strip().replace("\n", "\\n")[:200]
    why = "; ".join(r.reasons)[:300]
    return f"{r.case.name}  {r.cls}  exit={r.rc}  stderr={err!r}  [{why}]"


def write_report(path: Path, binary: str, results, skipped, counts):
    out = [f"# gaitlab battery: `{binary}`", "", "| class | cases |", "|---|---|"]
    for k, v in counts.items():
        out.append(f"| {k} | {v} |")
    out.append(f"| skipped | {len(skipped)} |")
    out.append("")
    for cls in CLASSES[:-1] + ["battery-error"]:
        rs = [r for r in results if r.cls == cls]
        if not rs:
            continue
        out += [f"## {cls} ({len(rs)})", "", "| case | exit | expected | stderr (first 200 chars) | why |",
                "|---|---|---|---|---|"]
        for r in sorted(rs, key=lambda r: r.case.name):
            err = r.stderr.strip().replace("\n", " ").replace("|", "\\|")[:200]
            why = "; ".join(r.reasons).replace("|", "\\|").replace("\n", " ")[:300]
            out.append(f"| `{r.case.name}` | {r.rc} | {'/'.join(map(str, r.case.codes))} | {err} | {why} |")
        out.append("")
    if skipped:
        out += ["## skipped", ""] + [f"- `{c.name}`: {why}" for c, why in skipped] + [""]
    path.write_text("\n".join(out))


if __name__ == "__main__":
    sys.exit(main())
