"""Where the reference data are: ``taichi_sph/reference/``, the experiments' records,
converged simulations and analytic solutions, each file copied unchanged from its public
source (its PROVENANCE.md says which). The readers are in ``validation.reference``; the
config's checks ask ``reference_path`` whether a file a [validation] table names exists."""
import pathlib

REFERENCE_DIR = pathlib.Path(__file__).resolve().parent.parent / "reference"


def _available_files() -> list[str]:
    """Relative paths of all reference files, for error messages."""
    return sorted(p.relative_to(REFERENCE_DIR).as_posix() for p in REFERENCE_DIR.rglob("*")
                  if p.is_file())


def reference_path(relative: str | pathlib.PurePath) -> pathlib.Path:
    """Absolute path of a reference file given relative to ``taichi_sph/reference``.

    Raises FileNotFoundError, listing the available files, when the file does not exist or the
    path points outside the reference folder.
    """
    path = (REFERENCE_DIR / relative).resolve()
    if not path.is_relative_to(REFERENCE_DIR) or not path.is_file():
        listing = "\n  ".join(_available_files())
        raise FileNotFoundError(
            f"no reference file {str(relative)!r} in {REFERENCE_DIR}; available:\n  {listing}"
        )
    return path
