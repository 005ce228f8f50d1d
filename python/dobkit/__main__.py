"""Command line: ``python -m dobkit report [--out DIR]``."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any


def main(argv: list[str] | None = None) -> int:
    """Run the command line; the exit status (1 when a report section fails)."""
    parser = argparse.ArgumentParser(prog="python -m dobkit", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("report", help="run the paper's examples end to end, write a report")
    rep.add_argument("--out", default="dobkit-report", help="report folder (default: %(default)s)")
    args = parser.parse_args(argv)

    from dobkit.report import run

    started = time.perf_counter()

    def progress(done: int, total: int, section: Any) -> None:
        # one line per section on stderr, so that a long report shows where it is
        took = time.perf_counter() - started
        print(f"[{done}/{total}] {section.title} ({took:.1f} s)", file=sys.stderr, flush=True)

    sections = run(args.out, progress=progress)
    print(f"dobkit report written to {args.out}/report.md")
    for sec in sections:
        print(f"- {sec.title}")
        for line in sec.summary:
            print(f"    {line}")
        for fig in sec.figures:
            print(f"    figure: {args.out}/{fig}")
    failed = [s.title for s in sections if not s.ok]
    if failed:
        print(f"FAILED sections: {', '.join(failed)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
