"""Files of the bag layer that must never lose anything: atomic status files, and `remove_bag`,
the ONE function through which every `--overwrite` of the project removes a bag.

`remove_bag(BAG)` removes a bag directory and its logs `BAG.logs`, and nothing else:
- BAG must be a directory (not a file, not a symbolic link, not `.`, the working directory or
  one of its parents) holding only metadata.yaml and MCAP files (and the temporary files of
  this package), or nothing at all;
- the bag must be intact (metadata.yaml readable, every MCAP file with its header, footer and
  summary, every chunk's CRC right): a damaged bag is never removed, `pa10 bag recover` first;
- BAG.logs, when it exists, must hold only the files this project writes there (node logs,
  parameter files, composition files, the recorder's ready/status files, config.json).
Everything is checked before the first file is removed; a refusal is a BagError naming the
first offending entry and changes nothing.
"""
from __future__ import annotations

import fnmatch
import os
from pathlib import Path
from typing import Any

import yaml

from .errors import BagError

METADATA_FILE = "metadata.yaml"
LOGS_SUFFIX = ".logs"
# Entries of a bag directory: rosbag2's metadata and storage files, our temporaries.
_BAG_ENTRIES = (METADATA_FILE, "*.mcap", METADATA_FILE + ".tmp", "*.mcap.recovering", ".*.tmp-*")
# Entries of BAG.logs: what pa10_bringup's launcher and orchestrator write there.
_LOG_ENTRIES = ("*.log", "*.params.yaml", "*.composition.yaml", "config.json", "recorder.ready",
                "recorder.status.json", "publishers.json", "*.partial", ".*.tmp-*")


def logs_dir(bag: str | os.PathLike[str]) -> Path:
    """The log directory of a bag: BAG.logs beside BAG (BagError for `.`, `..`, `/`)."""
    bag = Path(bag)
    if bag.name in ("", ".", ".."):
        raise BagError(f"{bag} is not a bag name (a bag is a directory of its own: give its name)")
    return bag.with_name(bag.name + LOGS_SUFFIX)


def write_text_atomically(path: str | os.PathLike[str], text: str) -> None:
    """Write `path` so that a reader sees the old content or the whole new one, never a part:
    a temporary file in the same directory, flushed to disk, then renamed over `path`. On an
    error (a full disk) the temporary file is removed and the OSError raised."""
    path = Path(path)
    temporary = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(temporary, "w") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def _matches(name: str, patterns: tuple[str, ...]) -> bool:
    return any(fnmatch.fnmatchcase(name, p) for p in patterns)


def _refuse_special(path: Path, what: str) -> None:
    if path.is_symlink():
        raise BagError(f"refusing to remove {path}: it is a symbolic link, not a {what}")
    if not path.name or path.name in (".", ".."):
        raise BagError(f"refusing to remove {path}: not a {what} name")
    resolved, cwd = path.resolve(), Path.cwd().resolve()
    if resolved == cwd or resolved in cwd.parents or resolved == Path.home().resolve():
        raise BagError(f"refusing to remove {path}: it is the working directory, one of its "
                       f"parents or the home directory")
    if not path.is_dir():
        raise BagError(f"refusing to remove {path}: it is a file, not a {what}")


def _entries(directory: Path, patterns: tuple[str, ...], what: str) -> list[Path]:
    entries = sorted(directory.iterdir())
    for entry in entries:
        if entry.is_symlink() or not entry.is_file() or not _matches(entry.name, patterns):
            kind = "directory" if entry.is_dir() and not entry.is_symlink() else "file"
            raise BagError(f"refusing to remove {directory}: it is not a {what} (it holds the "
                           f"{kind} {entry.name})")
    return entries


def bag_problems(path: str | os.PathLike[str]) -> list[str]:
    """Why the bag directory `path` is not intact (empty when it is); reads every MCAP file."""
    from .scan import scan_mcap

    path = Path(path)
    problems = []
    expected: int | None = None
    info: Any = None
    mcaps = sorted(path.glob("*.mcap"))
    meta = path / METADATA_FILE
    if not meta.exists():
        problems.append(f"no {METADATA_FILE} (the recording was interrupted)")
    else:
        try:
            info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
            listed = [str(p) for p in info.get("relative_file_paths") or []]
        except (yaml.YAMLError, TypeError, KeyError, AttributeError, UnicodeDecodeError, OSError):
            problems.append(f"{METADATA_FILE} is not rosbag2 metadata")
        else:
            for name in listed:
                if not (path / name).is_file():
                    problems.append(f"{METADATA_FILE} lists {name}, which is missing")
            try:
                expected = int(info["message_count"])
            except (KeyError, TypeError, ValueError):
                expected = None
    for mcap in mcaps:
        try:
            scan = scan_mcap(mcap)
        except OSError as error:
            problems.append(f"{mcap.name}: cannot be read ({error.strerror})")
            continue
        problems.extend(f"{mcap.name}: {p}" for p in scan.problems())
        # the "rosbag2" metadata record (not CRC-checked) holds what metadata.yaml holds
        for record in scan.metadata:
            if record.name == "rosbag2" and len(mcaps) == 1 and isinstance(info, dict):
                try:
                    stored = yaml.safe_load(record.metadata.get("serialized_metadata", ""))
                except yaml.YAMLError:
                    stored = None
                if stored != info:
                    problems.append(f"{mcap.name}: its rosbag2 metadata record differs from "
                                    f"{METADATA_FILE}")
        counted = scan.summary_message_count
        if len(mcaps) == 1 and expected is not None and counted is not None and counted != expected:
            problems.append(f"{METADATA_FILE} counts {expected} messages, {mcap.name} {counted}")
    return problems


def removable_files(path: str | os.PathLike[str], *, logs: bool = True) -> list[Path]:
    """The files `remove_bag(path, logs=logs)` would remove; BagError when it would refuse."""
    path = Path(path)
    files: list[Path] = []
    if path.exists() or path.is_symlink():
        _refuse_special(path, "bag directory")
        files.extend(_entries(path, _BAG_ENTRIES, "bag directory"))
        if files:
            if not any(f.name == METADATA_FILE or f.suffix == ".mcap" for f in files):
                raise BagError(f"refusing to remove {path}: it is not a bag directory (no "
                               f"{METADATA_FILE}, no .mcap file)")
            problems = bag_problems(path)
            if problems:
                raise BagError(f"refusing to remove {path}: the bag is damaged ({problems[0]}); "
                               f"`pa10 bag recover {path}` saves what can be saved into "
                               f"{path}.recovered; remove {path} yourself if it is not needed")
    log_dir = logs_dir(path) if logs else None
    if log_dir is not None and (log_dir.exists() or log_dir.is_symlink()):
        _refuse_special(log_dir, "log directory")
        files.extend(_entries(log_dir, _LOG_ENTRIES, "log directory of a bag"))
    return files


def remove_bag(path: str | os.PathLike[str], *, logs: bool = True) -> list[Path]:
    """Remove the bag directory `path` (and, with `logs`, BAG.logs) as described in the module
    docstring; returns the files removed. A path that does not exist is nothing to remove."""
    path = Path(path)
    files = removable_files(path, logs=logs)
    try:
        for file in files:
            file.unlink()
        for directory in (path, logs_dir(path) if logs else None):
            if directory is not None and directory.is_dir() and not directory.is_symlink():
                directory.rmdir()  # empty now; an entry created meanwhile makes this fail, not vanish
    except OSError as error:
        raise BagError(f"cannot remove {error.filename or path}: {error.strerror}") from None
    return files
