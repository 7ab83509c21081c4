"""The ``curvenet`` console script: the Rust command line, in this process."""

import signal
import sys

from . import _native


def main() -> None:
    # Python's own SIGINT handler only sets a flag that native code never looks at; the default
    # action makes Ctrl-C end the command as it ends the Rust binary, and a bake replaces it
    # with its own (it stops between frames, writing nothing), as in the binary.
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    sys.exit(_native.cli_main(sys.argv))


if __name__ == "__main__":
    main()
