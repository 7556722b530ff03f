"""Verbs of ``python -m dialogue``: one module per verb, found automatically.

A verb module defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args, config) -> int``. Keep module imports light (import torch and other
heavy packages inside ``run``) so ``--help`` and ``parse`` start fast.
"""
