"""A scripted tutor teaching a robot session, resumable from whatever the session folder holds.

Used in-process by tests/test_session.py and as a subprocess that kills itself
(SIGKILL) at a chosen point: ``python session_driver.py FOLDER [POINT N]``, where
POINT is ``step`` (before the Nth save), ``commit`` (after the Nth step's log and
memory are written, before its journal record: the commit point), or ``replace``
(at the Nth rename of a complete temporary file: a session.json after its journal
record, or an atomic file write).
"""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from stub_perception import CentroidPerceiver, gaussian_world  # noqa: E402

from dialogue.acts import parse_acts  # noqa: E402
from dialogue.config import Config  # noqa: E402
from dialogue.manager import DialogueManager  # noqa: E402
from dialogue.policies.rules import load_rules  # noqa: E402
from dialogue.policies.threshold import RuleThreshold  # noqa: E402
from dialogue.robot import Robot  # noqa: E402
from dialogue.session import RobotSession  # noqa: E402

CONFIG = Config()
WORLD = gaussian_world(classes=3, instances=6, seed=1, spread=0.3)
ORDER = [WORLD[i] for i in (0, 1, 2, 3, 4, 5, 0, 2, 4, 1, 3, 5)]
BY_ID = {o.object_id: o for o in WORLD}


def tutor_turn(history, truth):
    last = history[-1].acts[0] if history else None
    if last is None or last.name in ("listen", "ask", "dont_know"):
        return parse_acts(f"inform(obj={truth})")
    if last.name in ("polar", "inform"):
        return parse_acts("ack()") if last["obj"] == truth else parse_acts(f"reject(); inform(obj={truth})")
    return ()


def make_robot() -> Robot:
    rules = load_rules(CONFIG.paths.resolve("policies") / "rules.yaml")
    return Robot(DialogueManager(rules, CONFIG), CentroidPerceiver(), RuleThreshold(), CONFIG, bin_size=4, seed=3)


def open_session(folder) -> RobotSession:
    return RobotSession(folder, make_robot(), views_of=lambda views_id: BY_ID[views_id].test_views)


def drive(session: RobotSession) -> None:
    """Teach every object of ORDER, carrying on from where the session stands."""
    robot = session.robot
    start = robot.objects
    if robot.current is not None:
        start -= 1
    for index in range(start, len(ORDER)):
        obj = ORDER[index]
        if robot.current is None or robot.objects <= index:
            session.meet(obj.test_views, obj.object_id, views_id=obj.object_id)
        while not robot.state.finished:
            session.hear(tutor_turn(robot.state.history, obj.label))
    if robot.current is not None:
        session.close()


def _kill_on(owner, name: str, n: int) -> None:
    real = getattr(owner, name)
    calls = [0]

    def wrapper(*args, **kwargs):
        calls[0] += 1
        if calls[0] == n:
            os.kill(os.getpid(), signal.SIGKILL)
        return real(*args, **kwargs)

    setattr(owner, name, wrapper)


def main(argv: list[str]) -> None:
    folder = argv[0]
    if len(argv) == 3:
        point, n = argv[1], int(argv[2])
        import dialogue.session as session_module
        import robotio.atomic as atomic

        if point == "step":
            _kill_on(RobotSession, "_save", n)
        elif point == "commit":
            _kill_on(session_module.RobotSession, "_append_journal", n)
        elif point == "replace":
            _kill_on(atomic.os, "replace", n)
        else:
            raise SystemExit(f"unknown kill point {point!r}")
    with open_session(folder) as session:
        drive(session)


if __name__ == "__main__":
    main(sys.argv[1:])
