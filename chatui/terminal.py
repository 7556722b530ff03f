"""The chat on a terminal: the rich screen (:mod:`chatui.screen`) redrawn before every prompt,
prompt_toolkit for the line you type (editing, history kept in the memory folder), a spinner
for anything slower than a second. Ctrl-C and Ctrl-D leave with everything saved.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from rich.console import Console

from chatui.app import Chat
from chatui.screen import Scene, render

__all__ = ["TerminalOutput", "run_interactive"]


class TerminalOutput:
    """Keeps the screen's :class:`~chatui.screen.Scene` and draws it."""

    def __init__(self, console: Console | None = None):
        self.console = console or Console(highlight=False)
        self.scene = Scene()
        self.messages: list[str] = []

    # the output protocol of chatui.app (everything lands on the screen at the next redraw)
    def info(self, text: str) -> None:
        pass  # notes are in the chat's transcript

    def help(self, text: str) -> None:
        self.messages.append(text)

    def sighting(self, chat: Chat, sighting, result) -> None:
        pass

    def learner(self, chat: Chat, result) -> None:
        pass

    def repeat(self, chat: Chat, text: str) -> None:
        pass

    def tutor(self, chat: Chat, text: str, result) -> None:
        pass

    def command(self, chat: Chat, text: str) -> None:
        pass

    def waiting(self, description: str) -> Callable[[], None]:
        status = self.console.status(description, spinner="dots")
        status.start()
        return status.stop

    def show(self, chat: Chat) -> None:
        scene = self.scene
        scene.status = chat.status()
        scene.labels = chat.labels()
        scene.order = chat.order
        scene.cells = dict(chat.cells)
        state = chat.robot.state
        scene.current = state.object_id if state is not None else None
        scene.transcript = list(chat.transcript)
        sighting = chat.sighting_now if state is not None and chat.sighting_now is not None \
            and chat.sighting_now.name == state.object_id else None
        scene.view = sighting.view if sighting is not None else None
        scene.path = sighting.path if sighting is not None else ""
        scene.note = ""
        if state is not None and state.finished:
            scene.note = "done with this one: an empty line moves on (or correct me)"
        self.console.clear()
        self.console.print(render(scene, colour=self.console.color_system is not None, width=self.console.width))
        for message in self.messages:
            self.console.print(message, markup=False)
        self.messages.clear()


def run_interactive(chat: Chat, output: TerminalOutput, history: Path) -> None:
    """Prompt, answer, redraw, until /quit, "bye", Ctrl-C or Ctrl-D."""
    from prompt_toolkit import PromptSession
    from prompt_toolkit.history import FileHistory

    prompt = PromptSession(history=FileHistory(str(history)))
    try:
        chat.start()
        while True:
            output.show(chat)
            try:
                line = prompt.prompt("T: ")
            except EOFError:
                break
            if not chat.handle(line):
                output.show(chat)
                break
    except KeyboardInterrupt:
        pass
    finally:
        chat.leave()
    output.console.print(f"[the robot is saved in {chat.folder}: {chat.robot.objects} object(s) met, "
                         f"tutoring cost {chat.robot.cost:g}; python chat.py carries on]", markup=False)
