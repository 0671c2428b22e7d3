"""What the bench scripts share: writing a report under results/ (its folder made first) and the
mpirun line for ranks on this one machine (Open MPI as root, shared memory only)."""
import os

MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe", "--bind-to", "none"]
MPI_ENV = dict(os.environ, OMPI_MCA_btl="self,vader")


def write_report(path, text, echo=True):
    """Writes text to path (creating its folder) and, with echo, prints it too."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)
    if echo:
        print(text)
