"""Terminal chat: the robot looks at objects one at a time, and you are its tutor.

The robot meets an object (the embedded world's, rendered on demand; or a Washington RGB-D
folder, your own images, a camera), classifies its views with its eyes (CNN features +
LB-SOINN) and either trusts itself and moves on, or talks: it asks, guesses, or says it does
not know. You answer in free text ("it's a coffee mug", "no, that's a lime", "yes"). It learns
an object's views as soon as the label is settled, and its threshold moves with the shipped RLT
policy at every bin. Everything is saved to the memory folder after every turn, so the next
``python chat.py`` carries on where this one stopped, mid-dialogue included.

On a terminal: the scene of the paper's Figure 3 (labels known, a map of the world with the
robot, the dialogue and the object's images). On a pipe: plain text, one robot turn per line
prefixed ``L:``, tutor lines read one at a time as they arrive; ``--jsonl``: one JSON object
per turn. With no input at all (or ``--demo``), the simulated tutor teaches a few objects.

Commands: /help /next /show PATH [DEPTH] /state /undo /save /quit; "bye" ends politely.
The front end is the ``chatui`` package; all the dialogue happens in
:class:`dialogue.session.RobotSession` over :class:`dialogue.robot.Robot`.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path

DEMO_OBJECTS = 4


def build_parser() -> argparse.ArgumentParser:
    """The chat's options (another front end may add its own to this parser)."""
    parser = argparse.ArgumentParser(prog="python chat.py", description=__doc__.splitlines()[0],
                                     epilog="commands in the chat: /help /next /show PATH [DEPTH] /say FILE.wav /state "
                                            "/undo /save /quit; \"bye\" ends politely")
    parser.add_argument("--memory", "--session", dest="memory", metavar="DIR",
                        help="the robot's memory folder (default: the config's paths.memory, memory/)")
    parser.add_argument("--fresh", "--new", dest="fresh", action="store_true",
                        help="start a new robot in that folder (the old one is kept aside; asks first on a terminal)")
    parser.add_argument("--world", metavar="WHERE",
                        help="what the robot looks at: the embedded world (default), a Washington RGB-D folder, "
                             "a folder of images (each image or sub-folder is one object), or camera:N")
    parser.add_argument("--objects", metavar="NAMES", help="the objects to show, in order, e.g. apple_1,coffee_mug_2 "
                        "(default: the whole world, shuffled by --seed)")
    parser.add_argument("--views", type=int, default=30, help="views per object (default 30)")
    parser.add_argument("--setting", choices=("FT", "RT", "RLT"), help="threshold policy (default: the config's)")
    parser.add_argument("--policy", metavar="JSON", help="dialogue policy file (default: policies/dialogue.json)")
    parser.add_argument("--config", metavar="YAML", help="configuration file")
    parser.add_argument("--seed", type=int, help="seed of the tour's order and of the robot (default: the config's)")
    parser.add_argument("--jsonl", action="store_true", help="print one JSON object per turn instead of text")
    parser.add_argument("--demo", action="store_true", help="the simulated tutor teaches a few objects")
    parser.add_argument("--serve", action="store_true",
                        help="serve the robot to the tablet page and clients instead (python -m dialogue serve)")
    parser.add_argument("--host", default="127.0.0.1", help="with --serve: the address (off loopback a token is needed)")
    parser.add_argument("--port", type=int, default=8000, help="with --serve: the port (default 8000)")
    return parser


def _holder(folder: Path) -> str | None:
    """Who holds the memory folder's lock (None: nobody)."""
    import fcntl

    lock = folder / "lock"
    if not lock.exists():
        return None
    with open(lock) as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return fh.read().strip() or "another process"
    return None


def _fresh(folder: Path, interactive: bool, say) -> bool:
    """Put an existing robot aside; False when you said no."""
    if not (folder / "session.json").exists():
        return True
    holder = _holder(folder)
    if holder is not None:
        raise RuntimeError(f"{folder}: this robot session is in use by {holder}; close that program first")
    if interactive:
        answer = input(f"{folder} holds a robot already. Start a new one (the old one is kept aside)? [y/N] ")
        if answer.strip().lower() not in ("y", "yes"):
            return False
    kept = folder.with_name(f"{folder.name}.{time.strftime('%Y%m%d-%H%M%S')}")
    folder.rename(kept)
    say(f"the previous robot was kept in {kept}")
    return True


def _order(world, args, seed: int) -> list[str]:
    import numpy as np

    if args.objects:
        order = [name.strip() for name in args.objects.split(",") if name.strip()]
        unknown = [n for n in order if n not in world.instances]
        if unknown:
            raise KeyError(f"no object {', '.join(unknown)} in {world.description} (e.g. {world.instances[0]})")
        return order
    instances = list(world.instances)
    if world.kind == "camera":
        return instances
    return [instances[i] for i in np.random.default_rng(seed).permutation(len(instances))]


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.serve:  # the same saved robot, served over HTTP and WebSocket (dialogue/server.py)
        from dialogue.config import load_config
        from dialogue.server import serve

        return serve(load_config(args.config), host=args.host, port=args.port, folder=args.memory, new=args.fresh,
                     objects=args.objects, views=args.views, setting=args.setting)
    started = time.perf_counter()
    stdin_open = sys.stdin is not None and not sys.stdin.closed
    interactive = stdin_open and sys.stdin.isatty() and sys.stdout.isatty() and not args.jsonl and not args.demo

    from chatui.app import Chat, JsonlOutput, PlainOutput, run_piped

    if interactive:
        from chatui.terminal import TerminalOutput

        output = TerminalOutput()
    else:
        output = JsonlOutput() if args.jsonl else PlainOutput()

    def fail(message: str) -> int:
        print(f"chat: error: {message}", file=sys.stderr)
        return 2

    from dialogue.config import load_config
    from robotio import YamlError

    try:
        config = load_config(args.config)
    except (YamlError, OSError) as exc:
        return fail(str(exc))
    if args.seed is not None:
        if args.seed < 0:
            return fail(f"--seed must be a non-negative integer, not {args.seed}")
        config = config.model_copy(update={"seed": args.seed})
    folder = Path(args.memory).expanduser() if args.memory else config.paths.resolve("memory")
    if folder.exists() and not folder.is_dir():
        return fail(f"--memory {folder}: not a folder (the robot's memory is a folder; name a new one)")
    holder = _holder(folder) if folder.is_dir() else None
    if holder is not None:  # refused at once, before the eyes and the CNN load (the session locks it again)
        return fail(f"{folder}: this robot session is in use by {holder}; close that program first, "
                    "or open another folder")
    say = output.info if not interactive else (lambda text: print(f"[{text}]", flush=True))
    try:
        if args.fresh and not _fresh(folder, interactive, say):
            return 1
    except RuntimeError as exc:
        return fail(str(exc))

    from chatui.worlds import Looker, open_world, warm_memory
    from dialogue.session import RobotSession, SessionError

    try:
        world = open_world(args.world, seed=config.dataset.world_seed, per_object=args.views,
                           data=config.paths.resolve("data"), dataset_config=config.dataset)
        order = _order(world, args, config.seed)
    except (KeyError, ValueError, OSError) as exc:
        return fail(str(exc).strip('"'))
    say(f"memory: {folder} | world: {world.description}")

    from dialogue.manager import load_manager
    from dialogue.robot import load_robot
    from vision.eyes import Eyes

    seer = Eyes(config.soinn, config.features, seed=config.seed, cache=config.paths.resolve("cache"),
                view_limit=args.views)
    looker = Looker(seer, warm=lambda: warm_memory(config.soinn))
    chat = Chat(world, order, looker, output, folder=folder)
    try:
        robot = load_robot(Eyes(config.soinn, config.features, seed=config.seed), config, args.setting,
                           manager=load_manager(config, args.policy) if args.policy else None)
    except (YamlError, OSError, ValueError) as exc:
        looker.close()
        return fail(str(exc))
    try:
        session = RobotSession(folder, robot, views_of=chat.views_of,
                               load_perceiver=lambda path: Eyes.load(path, config.features))
    except (SessionError, ValueError, OSError) as exc:
        looker.close()
        return fail(str(exc))
    chat.attach(session)

    def terminate(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminate)
    code = 0
    with session:
        try:
            if interactive:
                from chatui.terminal import run_interactive

                run_interactive(chat, output, folder / "history")
            elif args.demo or not stdin_open:
                chat.start()
                chat.demo(DEMO_OBJECTS)
            else:
                run_piped(chat, sys.stdin)
        except KeyboardInterrupt:
            chat.leave()
        except (OSError, ValueError) as exc:  # a photo or camera that cannot be read, a closed pipe
            chat.leave()
            code = fail(str(exc))
        finally:
            looker.close()
        if not interactive:
            robot = session.robot
            labels = ", ".join(getattr(robot.perceiver, "classes_", [])) or "none"
            try:
                say(f"session saved in {folder}: {robot.objects} object(s) met, tutoring cost {robot.cost:g}, "
                    f"labels known: {labels}; {time.perf_counter() - started:.1f} s")
            except BrokenPipeError:  # the reader left first: nothing more to tell it
                sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - so that the exit's flush is quiet
    return code


if __name__ == "__main__":
    sys.exit(main())
