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


def check_arguments(args: argparse.Namespace, config) -> None:
    """Every argument, before the world, the eyes and torch load (seconds): in words."""
    from pathlib import Path

    if not 0 < args.port < 65536:
        raise ValueError(f"--port must be 1..65535, got {args.port}")
    if args.views < 1:
        raise ValueError(f"--views must be at least 1, got {args.views}")
    if not args.rate > 0:
        raise ValueError(f"--rate must be above 0 requests/s, got {args.rate:g}")
    folder = Path(args.session) if args.session else config.paths.resolve("memory")
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"--session {folder}: not a folder (a session is a folder; name a new one)")
    if args.objects is not None:
        from vision.datasets.synthetic import OnDemandWorld, WorldSpec

        names = [n.strip() for n in args.objects.split(",") if n.strip()]
        if not names:
            raise ValueError("--objects: name at least one object, e.g. apple_1,coffee_mug_2")
        world = OnDemandWorld(WorldSpec(seed=config.dataset.world_seed))
        unknown = [n for n in names if n not in world.instances]
        if unknown:
            raise ValueError(f"--objects: no {', '.join(unknown[:5])} in the embedded world "
                             f"(e.g. {', '.join(world.instances[:3])})")


def run(args: argparse.Namespace, config) -> int:
    check_arguments(args, config)
    from dialogue.server import Limits, serve
    from dialogue.session import SessionError

    try:
        return serve(config, host=args.host, port=args.port, folder=args.session, new=args.new,
                     objects=args.objects, views=args.views, setting=args.setting, token=args.token,
                     asr=not args.no_asr, limits=Limits(rate=args.rate, burst=max(1, int(2 * args.rate))))
    except (SessionError, KeyError) as exc:
        raise ValueError(exc.args[0] if exc.args else str(exc)) from None
