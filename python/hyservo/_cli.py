"""The `hyservo` command of a pip installation: runs the command-line tool installed inside the
package (hyservo/bin/hyservo) with the same arguments."""
import os
import sys

from ._data import cli_path


def main():
    exe = cli_path()
    if exe is None:
        sys.stderr.write("hyservo: the command-line tool is not part of this installation of the "
                         "Python package (looked for bin/hyservo beside it; set HYSERVO_BIN)\n")
        return 127
    os.execv(str(exe), [str(exe)] + sys.argv[1:])
    return 0  # not reached: execv replaces the process


if __name__ == "__main__":
    sys.exit(main())
