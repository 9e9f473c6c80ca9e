"""What the Python tests that compare with the command-line tool share: the paths ctest gives
them (HYSERVO_BIN, HYSERVO_SOURCE_DIR, HYSERVO_EXAMPLE_PLUGIN), the shipped scenarios they use,
a CLI call that must succeed and a CSV read as the module's Table."""
import os
import subprocess

import hyservo

BIN = os.environ["HYSERVO_BIN"]
SRC = os.environ["HYSERVO_SOURCE_DIR"]
PLUGIN = os.environ["HYSERVO_EXAMPLE_PLUGIN"]
CASE1 = os.path.join(SRC, "scenarios", "consistent-case1.toml")
ROBUST = os.path.join(SRC, "scenarios", "robust-case1.toml")


def cli(*args):
    p = subprocess.run([BIN, *args], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p


def read_csv(path):
    with open(path) as f:
        return hyservo.Table.from_csv(f.read())
