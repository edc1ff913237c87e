"""`haptic-guide bench [--json] [--number N] [--repeats N]`: print `app.lab.bench.measure`."""

from __future__ import annotations

import argparse
import json

from app.lab.bench import measure


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("bench", help="print the median cost per call of controllers and world step")
    p.add_argument("--json", action="store_true", help="print one JSON object of name -> number")
    p.add_argument("--number", type=int, default=20000, help="calls per block (default 20000)")
    p.add_argument("--repeats", type=int, default=7, help="blocks (default 7)")
    return p


def run(args) -> int:
    out = measure(args.number, args.repeats)
    if args.json:
        print(json.dumps({k: round(v, 4) for k, v in out.items()}))
    else:
        for name, value in out.items():
            print(f"{name:40s} {value:10.3f}")
    return 0
