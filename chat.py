"""Terminal chat: you are the tutor of the robot, which looks at the embedded world's objects.

The robot meets one object at a time (rendered on demand from the embedded world,
30 views), classifies it with its eyes (CNN features + LB-SOINN), and either
trusts itself or talks: it asks, guesses, says it does not know. You answer in
free text ("it's a coffee mug", "no, that's a lime", "yes"). It learns an
object's views as soon as the label is settled, and its threshold moves with the
shipped RLT policy at every bin. Everything it learns and every turn is saved to
the session folder (``paths.memory``, ``memory/``) after each turn, so the next
``python chat.py`` carries on where this one stopped.

Commands: an empty line moves on once the robot is done with an object (or trusts
it); ``/next`` moves on at any time; ``/stop`` (or end of input, or "bye") ends.
With standard input not a terminal, lines are read from the pipe; with no input
at all (or ``--demo``), the simulated tutor plays the tutor for a few objects.

All the dialogue happens in :class:`dialogue.session.RobotSession`; this file
only picks the next object, reads your lines and prints the robot's.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

DEMO_OBJECTS = 4


def _build(args: argparse.Namespace):
    """The session (robot + folder) and the world it looks at."""
    import numpy as np

    from dialogue.config import load_config
    from dialogue.robot import load_robot
    from dialogue.session import RobotSession
    from vision.datasets.synthetic import OnDemandWorld, WorldSpec
    from vision.eyes import Eyes

    config = load_config(args.config)
    folder = Path(args.session) if args.session else config.paths.resolve("memory")
    if args.new and folder.exists():
        kept = folder.with_name(f"{folder.name}.{time.strftime('%Y%m%d-%H%M%S')}")
        folder.rename(kept)
        print(f"[the previous session was kept in {kept}]")
    world = OnDemandWorld(WorldSpec(seed=config.dataset.world_seed), per_object=args.views)
    if args.objects:
        order = [name.strip() for name in args.objects.split(",") if name.strip()]
        for name in order:
            world.category_of(name)  # a clear error for an unknown instance
    else:
        instances = list(world.instances)
        order = [instances[i] for i in np.random.default_rng(config.seed).permutation(len(instances))]
    by_identity = {world.identity(name): name for name in order}

    def load_eyes(path):
        return Eyes.load(path, config.features)

    eyes = Eyes(config.soinn, config.features, seed=config.seed)
    robot = load_robot(eyes, config, args.setting)
    session = RobotSession(folder, robot, views_of=lambda views_id: world.views(by_identity[views_id]),
                           load_perceiver=load_eyes)
    return session, world, order, folder


def _status(session, order: Sequence[str]) -> str:
    robot = session.robot
    return (f"[object {robot.objects} of {len(order)} | threshold {robot.threshold:.2f} | "
            f"cost so far {robot.cost:g} | knows {len(robot.perceiver.classes_)} label(s)]")


def _say(result) -> None:
    if result.acts:
        print(f"L: {result.text or '(listens)'}", flush=True)


def _meet_next(session, world, order: Sequence[str]) -> bool:
    """Show the robot the next object; False when the tour is over."""
    robot = session.robot
    if robot.objects >= len(order):
        return False
    name = order[robot.objects]
    started = time.perf_counter()
    result = session.meet(world.views(name), name, views_id=world.identity(name))
    print(_status(session, order) + f"  ({time.perf_counter() - started:.1f} s to look)")
    state = result.state
    if state.trusted:
        print(f"[classified: {state.label} ({state.confidence:.2f} > {state.threshold:.2f}): trusted, no question"
              " - an empty line moves on, or correct me]", flush=True)
    _say(result)
    return True


def _lines(interactive: bool) -> Iterator[str]:
    while True:
        try:
            yield input("T: ")
        except EOFError:
            print()
            return


def _converse(session, world, order: Sequence[str], lines: Iterator[str], echo: bool) -> None:
    robot = session.robot
    if robot.current is None or robot.state.finished:
        if robot.current is not None:
            session.close()
        if not _meet_next(session, world, order):
            print("[every object has been met]")
            return
    else:
        print(_status(session, order) + f"  (carrying on with {robot.state.object_id})")
        said = [line for line in session.log() if line.get("speaker") == "L" and line.get("text")]
        if said:
            print(f"L: {said[-1]['text']}", flush=True)
    for line in lines:
        text = line.strip()
        if echo:
            print(f"T: {text}")
        if text in ("/stop", "/quit"):
            break
        done = robot.state.finished
        if text == "/next" or (not text and done):
            if not _meet_next(session, world, order):
                print("[every object has been met]")
                break
            continue
        result = session.hear(text)
        _say(result)
        if any(a.name == "bye" for a in result.understood):
            break
        if result.state.finished and not result.acts and done:
            # the tutor's closing words ("good job") after the robot was done: on to the next object
            if not _meet_next(session, world, order):
                print("[every object has been met]")
                break
    if robot.current is not None:
        session.close()


def _demo(session, world, order: Sequence[str]) -> None:
    """The simulated tutor (the n-gram model, speaking through its templates) teaches a few objects."""
    import numpy as np

    from dialogue.simulator import TutorSimulator

    tutor = TutorSimulator.from_config(session.robot.config)
    rng = np.random.default_rng(0)
    robot = session.robot
    print("[demo: the simulated tutor plays the tutor]")
    if robot.current is not None:
        session.close()
    for _ in range(DEMO_OBJECTS):
        if not _meet_next(session, world, order):
            break
        truth = {"obj": world.category_of(robot.state.object_id)}
        while not robot.state.trusted:
            meant, text, _ = tutor.respond(robot.state.history, truth, rng)
            print(f"T: {text or '(says nothing)'}")
            result = session.hear(text, spoken=meant)
            _say(result)
            if robot.state.finished and not result.acts:
                break
            if robot.current.turns >= robot.config.dialogue.max_turns:
                break
        session.close()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demo", action="store_true", help="the simulated tutor teaches a few objects")
    parser.add_argument("--session", metavar="DIR", help="session folder (default: paths.memory, memory/)")
    parser.add_argument("--new", action="store_true", help="start a new session (the old folder is kept aside)")
    parser.add_argument("--objects", metavar="NAMES", help="the objects to show, e.g. apple_1,coffee_mug_2 "
                        "(default: the whole embedded world, shuffled)")
    parser.add_argument("--setting", choices=("FT", "RT", "RLT"), help="threshold policy (default: the config's)")
    parser.add_argument("--views", type=int, default=30, help="views per object (default 30)")
    parser.add_argument("--config", metavar="YAML", help="configuration file")
    args = parser.parse_args(argv)
    from dialogue.session import SessionError

    try:
        session, world, order, folder = _build(args)
    except (SessionError, KeyError, ValueError) as exc:
        print(f"chat: {exc}", file=sys.stderr)
        return 2
    with session:
        stdin_open = sys.stdin is not None and not sys.stdin.closed
        piped = [] if args.demo or not stdin_open or sys.stdin.isatty() else list(sys.stdin)
        if stdin_open and not args.demo and sys.stdin.isatty():
            print("You are the tutor. Answer the robot in your own words; /next, /stop.")
            _converse(session, world, order, _lines(interactive=True), echo=False)
        elif any(line.strip() for line in piped):
            _converse(session, world, order, (line.rstrip("\n") for line in piped), echo=True)
        else:
            _demo(session, world, order)
        robot = session.robot
        print(f"[session saved in {folder}: {robot.objects} object(s) met, tutoring cost {robot.cost:g}, "
              f"labels known: {', '.join(robot.perceiver.classes_) or 'none'}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
