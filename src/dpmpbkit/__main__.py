"""Command line: ``python -m dpmpbkit --help``. Calls the same functions as the notebooks."""

from __future__ import annotations

import argparse
import json
import sys

from .config import COLLECTION_METHODS, ConfigError, load_params


def _cmd_check_params(args) -> int:
    load_params(args.params)
    print(f"{args.params}: valid")
    return 0


def _cmd_collect(args) -> int:
    from .experiments import run_collection
    from .metrics import collect_metrics

    params = load_params(args.params)
    dataset = run_collection(params, args.method, args.out, progress=not args.quiet)
    print(json.dumps(collect_metrics(dataset)))
    return 0


def _cmd_bench(args) -> int:
    from .bench import main as bench_main

    return bench_main(args.parts)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dpmpbkit", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("check-params", help="validate a params.yaml and exit")
    p.add_argument("--params", default="params.yaml")
    p.set_defaults(func=_cmd_check_params)

    p = sub.add_parser("collect", help="E1: collect the simulated body states with one method")
    p.add_argument("method", choices=COLLECTION_METHODS)
    p.add_argument("--params", default="params.yaml")
    p.add_argument("--out", required=True, help="output .npz")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_collect)

    p = sub.add_parser("bench", help="benchmarks that print figures (same as python -m dpmpbkit.bench)")
    p.add_argument("parts", nargs="*", default=["sim"])
    p.set_defaults(func=_cmd_bench)

    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
