"""``make release-examples``: add new valid examples to ``schemas/examples/RELEASED``.

Existing entries are never rewritten: an example whose bytes changed is an
error, because released documents must stay valid forever.
"""

from __future__ import annotations

import hashlib
import sys

from tests.contract.test_schemas import EXAMPLES, RELEASED, VALID, _manifest


def main() -> int:
    released = _manifest() if RELEASED.exists() else {}
    added = []
    for path in VALID:
        name = str(path.relative_to(EXAMPLES))
        digest = hashlib.sha256(path.read_bytes()).hexdigest()
        if name in released and released[name] != digest:
            print(
                f"released example {name} was edited: restore it, add a new version",
                file=sys.stderr,
            )
            return 1
        if name not in released:
            added.append(f"{digest}  {name}")
    if added:
        header = "" if RELEASED.exists() else "# sha256 and path of every released valid example\n"
        with RELEASED.open("a") as out:
            out.write(header + "\n".join(added) + "\n")
    print(f"{len(added)} examples released, {len(released)} already")
    return 0


if __name__ == "__main__":
    sys.exit(main())
