"""The terminal chat's front end (``python chat.py``): worlds and the background looker
(:mod:`chatui.worlds`), the loop and the pipe's plain and JSON outputs (:mod:`chatui.app`), the
rich screen (:mod:`chatui.screen`) and the terminal's prompt (:mod:`chatui.terminal`).

It composes the two sides, vision (what the robot sees) and dialogue (the robot, its saved
session), and holds no dialogue logic: every decision is :class:`dialogue.robot.Robot`'s.
It is a package of its own, not part of ``dialogue/``, so that the dialogue side never depends
on vision's datasets and cameras, and ``chat.py`` stays a short command line that other front
ends (a server flag) can extend.
"""
