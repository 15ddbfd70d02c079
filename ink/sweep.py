"""A sweep's parent and its jobs (``python -m ink.run -m ...``): what each job leaves in its
directory, how a signal stops the whole sweep, and the watcher that ends a killed parent's workers.

- Each job's directory holds ``.ink-job`` (host and pid) while the job runs and ``exit.json``
  (``{"job", "exit", "trace", "ran"}``) once it ended; the sweep's summary reads them back.
- Ctrl-C or SIGTERM to the parent (:func:`stop`) writes ``.ink-stop`` in the sweep directory, so
  that a job starting after it does not run, and forwards the signal to the jobs running on this
  host: each records its goal as ``interrupted`` and closes its trace, as a single run does. The
  parent then exits 130 / 143 naming the traces written (:func:`summary`). On a cluster
  (submitit) the jobs not yet started stop; running ones end by the scheduler's own cancel.
- A parent killed outright (SIGKILL) cannot say so: its watcher (:func:`watch`, a process of its
  own) keeps the list of the parent's descendants, and when the parent dies without having said
  ``done`` it sends them SIGTERM (a running job closes its trace) and, :data:`GRACE` seconds
  later, SIGKILL (a launcher's idle workers and resource trackers would otherwise live on under
  PID 1, holding the caller's stdout open).
"""

from __future__ import annotations

import json
import os
import select
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ink.output import write_text

STOP = ".ink-stop"  # in the sweep directory: the signal that stopped the sweep
RUNNING = ".ink-job"  # in a job's directory while it runs: "HOST PID"
EXIT = "exit.json"  # in a job's directory once it ended
GRACE = 5.0  # seconds between the watcher's SIGTERM and its SIGKILL
POLL = 0.5  # seconds between the watcher's looks at the parent's descendants


# -- the jobs' records ------------------------------------------------------------------------------

@dataclass(frozen=True)
class JobEnd:
    """One job's ``exit.json``: its overrides, exit status, trace (None: none written) and whether it ran."""

    job: str
    exit: int
    trace: str | None = None
    ran: bool = True


def record_end(job_dir: Path, end: JobEnd) -> None:
    write_text(job_dir / EXIT, json.dumps(end.__dict__))


def read_end(job_dir: Path) -> JobEnd | None:
    f = job_dir / EXIT
    if not f.is_file():
        return None
    d = json.loads(f.read_text())
    return JobEnd(str(d["job"]), int(d["exit"]), d.get("trace"), bool(d.get("ran", True)))


def job_dirs(sweep_dir: Path) -> list[Path]:
    """The sweep's job directories, in the launcher's order (0, 1, 2, ..., 10, not as text)."""
    dirs = [p for p in sweep_dir.iterdir() if p.is_dir() and not p.name.startswith(".")]
    return sorted(dirs, key=lambda p: (not p.name.isdigit(), int(p.name) if p.name.isdigit() else 0, p.name))


def failures(sweep_dir: Path) -> list[str]:
    """The jobs of the sweep that exited non-zero (from their ``exit.json``), and those that left a
    job directory without one (a worker that died)."""
    out = []
    for d in job_dirs(sweep_dir):
        end = read_end(d)
        if end is not None:
            if end.exit:
                out.append(f"{end.job} (exit {end.exit})")
        elif any(d.iterdir()):
            out.append(f"{d.name} (no exit.json: the job's process died)")
    return out


# -- a signal to the parent -------------------------------------------------------------------------

def stopped_by(sweep_dir: Path) -> int | None:
    """The signal that stopped the sweep (None: it was not stopped)."""
    try:
        return int((sweep_dir / STOP).read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def clear(sweep_dir: Path) -> None:
    """Forgets an earlier stop of a sweep into ``sweep_dir`` (a new sweep begins there)."""
    (sweep_dir / STOP).unlink(missing_ok=True)


@contextmanager
def running(job_dir: Path) -> Iterator[None]:
    """Marks ``job_dir``'s job as running in this process (for :func:`stop` to forward a signal)."""
    mark = job_dir / RUNNING
    write_text(mark, f"{socket.gethostname()} {os.getpid()}\n")
    try:
        yield
    finally:
        mark.unlink(missing_ok=True)


def stop(sweep_dir: Path, signum: int) -> list[int]:
    """Stops the sweep: no job starts after this, and the running jobs on this host get ``signum``.
    Returns the pids signalled. Called from a signal handler: only files and ``kill``."""
    sweep_dir.mkdir(parents=True, exist_ok=True)
    if stopped_by(sweep_dir) is None:
        write_text(sweep_dir / STOP, f"{int(signum)}\n")
    host, sent = socket.gethostname(), []
    for d in job_dirs(sweep_dir):
        try:
            where, pid = (d / RUNNING).read_text().split()
        except (OSError, ValueError):
            continue
        if where == host and int(pid) != os.getpid():
            try:
                os.kill(int(pid), signum)
                sent.append(int(pid))
            except (ProcessLookupError, PermissionError):
                pass
    return sent


def summary(sweep_dir: Path, signum: int) -> str:
    """What the parent says when a signal stopped the sweep: how many jobs ran, the traces written."""
    ends = [(d, read_end(d)) for d in job_dirs(sweep_dir)] if sweep_dir.is_dir() else []
    traces = [f"{e.trace} (exit {e.exit})" for _, e in ends if e and e.trace]
    counts = [f"{sum(1 for _, e in ends if e and e.ran)} job(s) ran", f"{sum(1 for _, e in ends if e and not e.ran)} not started"]
    lost = [d.name for d, e in ends if e is None and any(d.iterdir())]
    if lost:
        counts.append(f"{len(lost)} without an exit record ({', '.join(lost)})")
    head = f"interrupted by {signal.Signals(signum).name}: the sweep {sweep_dir} stopped: {', '.join(counts)}"
    return head + ("; traces written:\n  " + "\n  ".join(traces) if traces else "; no trace written")


# -- the watcher of a parent that may be killed -----------------------------------------------------

DONE = b"done\n"  # the parent's last words to its watcher: it exits by itself, nothing to end


def watch(parent: int | None = None) -> subprocess.Popen[bytes]:
    """Starts the watcher of this process (the sweep's parent); :func:`release` it at a normal end."""
    parent = os.getpid() if parent is None else parent
    return subprocess.Popen([sys.executable, "-m", "ink.sweep", str(parent)], stdin=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


def release(watcher: subprocess.Popen[bytes]) -> None:
    """The parent ends by itself: its watcher leaves the workers to the launcher's own shut-down."""
    try:
        assert watcher.stdin is not None
        watcher.stdin.write(DONE)
        watcher.stdin.close()
    except OSError:
        pass


def _process_table() -> dict[int, tuple[int, str]]:
    """pid -> (parent pid, start time) of every process (the start time tells a reused pid)."""
    table: dict[int, tuple[int, str]] = {}
    if os.path.isdir("/proc/self"):
        for entry in os.listdir("/proc"):
            if entry.isdigit():
                try:
                    with open(f"/proc/{entry}/stat", "rb") as f:
                        fields = f.read().rsplit(b")", 1)[1].split()
                except OSError:
                    continue
                table[int(entry)] = (int(fields[1]), fields[19].decode())
        return table
    out = subprocess.run(["ps", "-A", "-o", "pid=", "-o", "ppid=", "-o", "lstart="], capture_output=True, text=True).stdout
    for line in out.splitlines():
        pid, ppid, *start = line.split()
        table[int(pid)] = (int(ppid), " ".join(start))
    return table


def descendants(root: int, table: dict[int, tuple[int, str]]) -> dict[int, str]:
    """The processes below ``root`` in ``table``: pid -> start time."""
    children: dict[int, list[int]] = {}
    for pid, (ppid, _) in table.items():
        children.setdefault(ppid, []).append(pid)
    out, todo = {}, list(children.get(root, []))
    while todo:
        pid = todo.pop()
        if pid not in out and pid != os.getpid():
            out[pid] = table[pid][1]
            todo.extend(children.get(pid, []))
    return out


def end_processes(known: dict[int, str], grace: float = GRACE) -> None:
    """SIGTERM to each of ``known`` still alive (same pid, same start), SIGKILL to those left after ``grace``."""
    def alive() -> list[int]:
        table = _process_table()
        return [p for p, start in known.items() if p in table and table[p][1] == start]

    for pid in alive():
        try:
            os.kill(pid, signal.SIGTERM)
        except OSError:
            pass
    deadline = time.monotonic() + grace
    while time.monotonic() < deadline and alive():
        time.sleep(0.1)
    for pid in alive():
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


def _watcher(parent: int) -> int:
    """The watcher's loop: until the parent says done (or its pipe closes with it), record the
    parent's descendants every :data:`POLL` seconds; a parent gone without a word: end them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C at the terminal is the parent's to handle
    known: dict[int, str] = {}
    said = b""
    while True:
        known.update(descendants(parent, _process_table()))
        ready, _, _ = select.select([sys.stdin.buffer], [], [], POLL)
        if ready:
            chunk = os.read(sys.stdin.fileno(), 64)
            said += chunk
            if said.endswith(DONE):
                return 0
            if not chunk:  # the pipe closed without a word: the parent died
                break
    end_processes(known)  # (it signals only those still alive with the start time recorded)
    return 0


if __name__ == "__main__":
    sys.exit(_watcher(int(sys.argv[1])))
