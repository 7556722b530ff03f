"""``serve``: the robot's server for the tablet and other clients (HTTP + WebSocket, ``dialogue.server``).

Binds 127.0.0.1 by default. Any other address needs an access token on every
request: ``DIALOGUE_TOKEN``, ``--token``, or one generated and printed once.
"""

from __future__ import annotations

import argparse

HELP = "serve the robot's session to the tablet page and other clients (HTTP + WebSocket API v1)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1; any other "
                        "address requires the access token)")
    parser.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    parser.add_argument("--session", metavar="DIR", help="session folder (default: paths.memory, memory/)")
    parser.add_argument("--new", action="store_true", help="start a new session (the old folder is kept aside)")
    parser.add_argument("--objects", metavar="NAMES", help="the objects to show, e.g. apple_1,coffee_mug_2 "
                        "(default: the whole embedded world, shuffled)")
    parser.add_argument("--setting", choices=("FT", "RT", "RLT"), help="threshold policy (default: the config's)")
    parser.add_argument("--views", type=int, default=30, help="views per object (default 30)")
    parser.add_argument("--token", help="the access token (default: DIALOGUE_TOKEN; off loopback, generated)")
    parser.add_argument("--no-asr", action="store_true", help="no offline recogniser (POST /v1/audio answers 503)")
    parser.add_argument("--rate", type=float, default=50.0, help="requests/s per client address (default 50)")


def run(args: argparse.Namespace, config) -> int:
    import sys

    from dialogue.server import Limits, serve
    from dialogue.session import SessionError

    if not 0 < args.port < 65536:
        print(f"serve: --port must be 1..65535, got {args.port}", file=sys.stderr)
        return 2
    try:
        return serve(config, host=args.host, port=args.port, folder=args.session, new=args.new,
                     objects=args.objects, views=args.views, setting=args.setting, token=args.token,
                     asr=not args.no_asr, limits=Limits(rate=args.rate, burst=max(1, int(2 * args.rate))))
    except (SessionError, KeyError, ValueError) as exc:
        print(f"serve: {exc}", file=sys.stderr)
        return 2
