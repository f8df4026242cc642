"""Where a command's outputs go: the inputs it was given (files, folders, recursively) and one output path per
clip, a file or a folder, never replacing an existing file unless asked."""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from loligo.errors import LoligoError


@dataclass(frozen=True)
class Input:
    """A file to read and the folder, relative to the folder it was found in, that its outputs keep."""

    path: Path
    subfolder: Path = Path()


def collect_inputs(paths: Iterable[Path], suffixes: Iterable[str], recursive: bool = False) -> list[Input]:
    """The files named and those in the folders named whose names end with one of ``suffixes`` (sorted; with
    ``recursive`` the subfolders too, each file keeping its subfolder). A missing path is an error."""
    ends = tuple(s.lower() for s in suffixes)
    found: list[Input] = []
    for p in paths:
        if p.is_dir():
            pattern = p.rglob("*") if recursive else p.iterdir()
            files = sorted(f for f in pattern if f.is_file() and f.name.lower().endswith(ends))
            found += [Input(f, f.parent.relative_to(p)) for f in files]
        elif p.exists():
            found.append(Input(p))
        else:
            raise LoligoError(f"{p}: no such file or folder")
    return found


def stem_of(path: Path, suffixes: Iterable[str]) -> str:
    """The file name without its format's suffix (``104_30.acl.sjson`` -> ``104_30``)."""
    name = path.name
    for ext in sorted(suffixes, key=len, reverse=True):
        if name.lower().endswith(ext):
            return name[: -len(ext)]
    return path.stem


def _safe(name: str) -> str:
    """A clip name as part of a file name: path separators and control characters become ``_``."""
    return re.sub(r"[\x00-\x1f/\\:]", "_", name).strip(". ") or "clip"


@dataclass(frozen=True)
class Destination:
    """Where the outputs go: one file (``is_folder`` False: exactly one output) or a folder (created when
    needed), outputs named after their input and, for a file of several clips, the clip. ``force`` allows
    replacing an existing file."""

    path: Path
    is_folder: bool
    force: bool = False

    @classmethod
    def from_options(cls, output: str | None, output_dir: str | None, force: bool, inputs: int) -> Destination:
        """``-o PATH`` (a trailing ``/`` or an existing folder: a folder; else a file, for one input only),
        ``--output-dir DIR``, or neither: the current folder. Text, not a Path: a Path drops the ``/``."""
        if output is not None and output_dir is not None:
            raise LoligoError("give -o or --output-dir, not both")
        if output_dir is not None:
            return cls(Path(output_dir), True, force)
        if output is None:
            return cls(Path(), True, force)
        if output.endswith(("/", os.sep)) or Path(output).is_dir():
            return cls(Path(output), True, force)
        if inputs > 1:
            raise LoligoError(
                f"-o {output} names one file but there are {inputs} inputs: give a folder (-o {output}/ or "
                f"--output-dir {output})"
            )
        return cls(Path(output), False, force)

    def paths(self, item: Input, stem: str, clip_names: list[str], suffix: str, of_several: bool = False) -> list[Path]:
        """One output path per clip of ``item`` (named after the clip too if there are several, or if
        ``of_several``: picked from a file of several); an error if one exists (without ``force``) or if a file
        destination would get several."""
        if not self.is_folder:
            if len(clip_names) > 1:
                raise LoligoError(
                    f"{item.path}: holds {len(clip_names)} animations ({', '.join(clip_names)}) but -o {self.path} "
                    "names one file: pick one with --clip NAME|INDEX or give a folder"
                )
            outs = [self.path]
        else:
            folder = self.path / item.subfolder
            if len(clip_names) == 1 and not of_several:
                names = [stem]
            else:
                names = [f"{stem}-{_safe(n) if n else i}" for i, n in enumerate(clip_names)]
                if len(set(names)) < len(names):  # two animations of the same name: their indices tell them apart
                    names = [f"{stem}-{i}" for i in range(len(clip_names))]
            outs = [folder / f"{n}{suffix}" for n in names]
        for out in outs:
            if out.exists() and not self.force:
                raise LoligoError(f"{out}: exists; use --force to replace it")
        if not self.is_folder and not self.path.parent.is_dir():
            # A folder is created when asked for; a file's folder is not (a mistyped path would leave folders).
            raise LoligoError(f"{self.path}: cannot write: No such file or directory")
        for out in outs:
            out.parent.mkdir(parents=True, exist_ok=True)
        return outs


def failure(source: str, exc: LoligoError | OSError) -> dict:
    """The record of an input that could not be done: ``{"input", "error"}`` with one line naming the file."""
    if isinstance(exc, OSError):
        return {"input": source, "error": f"{exc.filename or source}: {exc.strerror or exc}"}
    return {"input": source, "error": str(exc)}
