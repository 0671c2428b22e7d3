"""How the Python experiments hand in a result: the file written whole or not at all (a temporary
beside it, then a rename), and the same text on stdout."""
import os


def write_result(path, text):
    with open(path + ".tmp", "w") as fh:
        fh.write(text)
    os.replace(path + ".tmp", path)
    print(text, end="")
