"""``python -m services.dialog``: the dialog (deliberative layer)."""

from __future__ import annotations

import argparse
import sys

from common.bus import Bus
from common.service import run_service
from services.dialog.node import DialogNode


def declare(bus: Bus, _args: argparse.Namespace) -> None:
    DialogNode(bus)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m services.dialog",
        description="The dialog: typed utterances in, the robot's replies out.",
    )
    return run_service("dialog", declare, argv, parser=parser)


if __name__ == "__main__":
    sys.exit(main())
