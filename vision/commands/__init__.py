"""Verbs of ``python -m vision``: one module per verb, found automatically.

A verb module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``. Import heavy packages (torch, cv2) inside ``run``.
"""
