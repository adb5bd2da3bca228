"""The run manifest: what a batch run was given (inputs, settings), what it ran with
(versions) and how far it got, in ``<out>.manifest.json`` beside its first output.

It is written atomically before the first item and rewritten as the run goes, so an
interrupted or killed run always leaves one; a rerun compares its settings with it and
refuses to resume under different ones (:func:`check_same_settings`).
"""

from __future__ import annotations

import hashlib
import json
import platform
from dataclasses import dataclass, field
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any

from seacam import __version__
from seacam.errors import BadInputError
from seacam.io.atomic import atomic_write_text
from seacam.io.jsonfile import dumps_json, to_jsonable

__all__ = ["Manifest", "manifest_path", "read_manifest", "settings_fingerprint", "check_same_settings",
           "versions", "file_sha256"]

_PACKAGES = ("numpy", "scipy", "opencv-contrib-python-headless", "numba", "dask", "distributed")


def manifest_path(out: Path) -> Path:
    """The manifest of a run whose (first) output is ``out``: ``<out>.manifest.json``."""
    out = Path(out)
    return out.with_name(out.name + ".manifest.json")


def versions() -> dict[str, str | None]:
    """Python's and the installed packages' versions that the results depend on."""
    found: dict[str, str | None] = {"seacam": __version__, "python": platform.python_version()}
    for name in _PACKAGES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = None
    return found


def settings_fingerprint(settings: dict[str, Any]) -> str:
    """SHA-256 of the settings as canonical JSON (sorted keys, NaN as null): equal settings,
    equal fingerprint."""
    text = json.dumps(to_jsonable(settings), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def file_sha256(path: Path, flag: str) -> str:
    """SHA-256 of a file the results depend on (a resume under another file is refused);
    an unreadable file is a BadInputError naming ``flag``."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as error:
        raise BadInputError(flag, f"cannot be read: {error.strerror or error}", str(path)) from None


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


@dataclass
class Manifest:
    """One run's record.

    ``settings`` are what make the results (the user's options, files' identities): a
    resume must have the same. ``flags`` names the user's option for a settings key that is
    not itself an option (``dsm_sigma_cells`` -> ``--equal-weights``). ``inputs`` are the
    items' names in order; ``outputs`` the files the run writes; ``status`` is
    ``running``, ``interrupted`` or ``done``.
    """

    command: str
    settings: dict[str, Any]
    inputs: list[str] = field(default_factory=list)
    outputs: list[str] = field(default_factory=list)
    flags: dict[str, str] = field(default_factory=dict)
    status: str = "running"
    n_done: int = 0
    failed: list[dict] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    versions: dict[str, str | None] = field(default_factory=versions)
    started_utc: str = field(default_factory=_now)

    @property
    def fingerprint(self) -> str:
        return settings_fingerprint(self.settings)

    def as_dict(self) -> dict[str, Any]:
        return {"command": self.command, "status": self.status, "settings": self.settings,
                "fingerprint": self.fingerprint, "inputs": self.inputs, "n_items": len(self.inputs),
                "n_done": self.n_done, "failed": self.failed, "outputs": self.outputs, "flags": self.flags,
                **self.extra, "versions": self.versions, "started_utc": self.started_utc,
                "updated_utc": _now()}

    def write(self, path: Path) -> Path:
        """Write (atomically) to ``path``."""
        atomic_write_text(Path(path), dumps_json(self.as_dict()) + "\n")
        return Path(path)


def read_manifest(path: Path) -> dict[str, Any] | None:
    """An earlier run's manifest as a dict, or None if there is none; BadInputError if the
    file is not a manifest."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise BadInputError("--out", "is not a seacam run manifest (use --force to start over)", str(path)) from None
    if not isinstance(data, dict) or not isinstance(data.get("settings"), dict):
        raise BadInputError("--out", "is not a seacam run manifest (use --force to start over)", str(path))
    return data


def check_same_settings(previous: dict[str, Any], manifest: Manifest, where: str) -> None:
    """Refuse (BadInputError naming the user's option) when ``manifest``'s settings differ
    from those of the ``previous`` run's manifest dict."""
    if previous.get("command") != manifest.command:
        raise BadInputError("--out", f"was written by {previous.get('command')!r}, not {manifest.command!r} "
                                     "(use --force to start over)", where)
    old = to_jsonable(previous["settings"])
    new = to_jsonable(manifest.settings)
    if old == new:
        return
    for key in sorted(set(old) | set(new), key=lambda k: list(new).index(k) if k in new else len(new)):
        if old.get(key) != new.get(key):
            flag = manifest.flags.get(key, key)
            detail = "" if flag == key else f" ({key})"
            raise BadInputError(flag, f"differs from the earlier run's{detail}: {old.get(key)!r} then, "
                                      f"{new.get(key)!r} now; give the same to resume, or --force to start "
                                      "over", where)
