"""``rerun-importer-ink``: rerun's external importer for InK traces (a console script of the package).

rerun hands a file it opens to every executable on ``PATH`` named ``rerun-importer-*`` (its
external importer protocol, rerun >= 0.46; ``rerun-loader-*`` before): the file's path, then
``--application-id``, ``--recording-id``, ``--entity-path-prefix``, ``--static``, ``--time_*`` and
more. The importer streams a recording to stdout, or exits 66 (rerun's
``EXTERNAL_IMPORTER_INCOMPATIBLE_EXIT_CODE``) for a file it does not handle. This one streams the
view of ``python -m replay view`` (:func:`replay.view.log_trace`, its blueprint included) for an
InK trace, and says 66 at once for anything else: an ``.mcap`` whose header does not name InK's
profile is told apart from its first bytes, before numpy, rerun or InK are imported.

rerun 0.46 does not call external importers for the file types it opens itself (``.mcap`` among
them: its own MCAP importer, which shows InK's JSON channels as raw blobs; rerun issue #6530), so
the ways to reach this importer today are (docs/replay.md, "rerun")::

    rerun-importer-ink logs/run.mcap | rerun -            # the view in the viewer
    rerun-importer-ink logs/run.mcap > logs/run.rrd       # a recording any rerun 0.46 opens

and rerun itself, for every file it hands to external importers.
"""

from __future__ import annotations

import argparse
import struct
import sys
from pathlib import Path

INCOMPATIBLE = 66  # rerun.EXTERNAL_IMPORTER_INCOMPATIBLE_EXIT_CODE (checked by the tests, not imported here)
MCAP_MAGIC = b"\x89MCAP0\r\n"
HEADER_OP = 0x01
INK_PROFILE = "ink"  # ink.trace.mcap_io.PROFILE (checked by the tests, not imported here: it pulls in mcap)


def mcap_profile(path: Path) -> str | None:
    """The profile named by an MCAP file's header record, or None for a file that is not MCAP (read
    from its first bytes: the magic, then the header's opcode, length and profile string)."""
    try:
        with open(path, "rb") as f:
            head = f.read(len(MCAP_MAGIC) + 1 + 8 + 4 + 256)
    except OSError:
        return None
    if not head.startswith(MCAP_MAGIC) or len(head) < len(MCAP_MAGIC) + 13:
        return None
    at = len(MCAP_MAGIC)
    if head[at] != HEADER_OP:
        return None
    (n,) = struct.unpack_from("<I", head, at + 9)
    profile = head[at + 13:at + 13 + n]
    return profile.decode("utf-8", "replace") if len(profile) == n else None


def is_ink_trace(path: Path) -> bool:
    return mcap_profile(path) == INK_PROFILE  # by content: any name (rerun hands over only what it does not open itself)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rerun-importer-ink", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("filepath", help="the file rerun opens (an InK trace .mcap; anything else: exit 66)")
    ap.add_argument("--application-id", help="the application id rerun gives the file (default ink_replay)")
    ap.add_argument("--opened-application-id", help="(rerun's; unused)")
    ap.add_argument("--recording-id", help="the recording id rerun gives the file (default: a new one)")
    ap.add_argument("--opened-recording-id", help="(rerun's; unused)")
    ap.add_argument("--entity-path-prefix", default="", help="put every entity under this path")
    ap.add_argument("--static", action="store_true", help="(rerun's; ignored: the trace has its own timelines)")
    ap.add_argument("--play-seconds", type=float, default=5.0, help="how long the step timeline takes to play the run")
    return ap


def main(argv: list[str] | None = None) -> int:
    # parse_known_args: rerun may pass options this importer does not know (--time_sequence name=v, ...)
    args, _unknown = parser().parse_known_args(sys.argv[1:] if argv is None else argv)
    path = Path(args.filepath)
    if not is_ink_trace(path):
        return INCOMPATIBLE
    return import_trace(path, args)


def import_trace(path: Path, args: argparse.Namespace) -> int:
    """The view of the trace at ``path``, as a recording on stdout; a trace that cannot be read is
    one line on stderr and exit 1 (rerun shows the line)."""
    from ink.compose import USER_ERRORS, user_error
    from ink.plugins import guard
    from ink.trace import TraceError
    from replay.rebuild import load
    from replay.view import log_trace, run_blueprint, stream

    guard()  # a trace is data: no module it names is imported (INK_ALLOW_MODULES names any to allow)
    prefix = "/" + args.entity_path_prefix.strip("/") if args.entity_path_prefix.strip("/") else ""
    try:
        rec = load(path)
        for line in rec.warnings():
            print(line, file=sys.stderr)
        title, layout = run_blueprint(rec, args.play_seconds, prefix)
    except (TraceError, *USER_ERRORS) as exc:
        print(f"rerun-importer-ink: {exc if isinstance(exc, TraceError) else user_error(exc)}", file=sys.stderr)
        return 1
    out = stream(args.application_id or "ink_replay", recording_id=args.recording_id)
    out.send_recording_name(title)
    # held in memory and written here: rerun 0.46's own stdout sink hangs when the write fails (a full disk)
    memory = out.memory_recording()
    out.send_blueprint(layout, make_active=True, make_default=True)
    log_trace(rec, out, prefix)
    out.flush()
    from ink.output import disk_full, write_fd

    try:
        sys.stdout.flush()
        write_fd(sys.stdout.fileno(), memory.drain_as_bytes())
    except OSError as exc:  # a stream cannot be taken back: what reached it is said to be cut short
        print(f"rerun-importer-ink: {'disk full' if disk_full(exc) else exc.strerror or exc} writing the recording to the "
              "standard output: what reached it is cut short; free some space (or write elsewhere) and run it again",
              file=sys.stderr)
        return 1
    return 0


def cli() -> None:
    import signal

    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `rerun-importer-ink t.mcap | rerun -` closed early: quietly
    sys.exit(main())


if __name__ == "__main__":
    cli()
