"""The error hierarchy of cutpipe.

Every error a user can cause with bad input is a :class:`CutpipeError`. Its
message is one line that names the file, topic or column and the reason. The
CLI prints it as ``error: <message>`` and exits with code 1; anything else is
a bug and keeps its traceback.
"""

from __future__ import annotations

import re

__all__ = [
    "ArtifactError",
    "CalibrationError",
    "ConfigError",
    "CutpipeError",
    "IngestError",
    "OutputError",
    "SchemaVersionError",
    "library_reason",
    "one_line",
]

#: A bytes repr of more than 32 characters (libraries put raw buffers in messages).
_BYTES = re.compile(r"b'(?:[^'\\]|\\.){32,}'" + "|" + r'b"(?:[^"\\]|\\.){32,}"')
#: An absolute path of four or more parts.
_LONG_PATH = re.compile(r"(?<![\w.])/(?:[\w.@+-]+/){3,}[\w.@+-]+")
#: rosbags' parse error: "Could not parse:\n'<definition>'\n<offset>\n<rest>".
_ROSBAGS_PARSE = re.compile(r"Could not parse:\n'.*'\n(\d+)\n(.*)", re.S)


def _short_bytes(m: re.Match[str]) -> str:
    text = m.group(0)
    return f"{text[:26]}...{text[-1]} ({len(text)} chars)"


def library_reason(err: BaseException, limit: int = 120) -> str:
    """A library's exception as a short clause for a one-line message.

    YAML errors give their problem and line; a message-definition parse error
    of rosbags its position and the text there (not the whole definition);
    every other message its lines joined, bytes reprs shortened, cut at
    ``limit`` characters.
    """
    seen: list[BaseException] = []
    e: BaseException | None = err
    while e is not None and e not in seen:
        seen.append(e)
        problem, mark = getattr(e, "problem", None), getattr(e, "problem_mark", None)
        if problem and mark is not None:
            return f"YAML: {problem} at line {mark.line + 1}, column {mark.column + 1}"
        e = e.__cause__ or e.__context__
    text = str(err) or type(err).__name__
    if m := _ROSBAGS_PARSE.match(text):
        near = (m.group(2).strip().splitlines() or [""])[0]
        return f"message definition does not parse at character {m.group(1)} (near {near[:40]!r})"
    return one_line(text, limit)


def one_line(message: str, limit: int = 200) -> str:
    """``message`` on one line of at most ``limit`` characters.

    Lines are joined with "; ", runs of white space collapsed, bytes reprs
    shortened; a message still too long loses its middle (the file named at
    the start and the fix at the end both stay).
    """
    text = _BYTES.sub(_short_bytes, message)
    text = "; ".join(s.strip() for s in text.splitlines() if s.strip())
    text = re.sub(r"\s+", " ", text)
    if len(text) <= limit:
        return text
    # long absolute paths keep their last two parts (the store and the artifact, say)
    text = _LONG_PATH.sub(lambda m: ".../" + "/".join(m.group(0).split("/")[-2:]), text)
    if len(text) <= limit:
        return text
    tail = max(limit // 3, 1)
    return text[: limit - tail - 5] + " ... " + text[-tail:]


class CutpipeError(Exception):
    """Base of every error caused by bad input, configuration or artifacts."""


class ConfigError(CutpipeError):
    """The TOML configuration is unreadable or a key has a wrong value."""


class IngestError(CutpipeError):
    """A recording cannot be read: corrupt container, missing topic, bad samples."""


class ArtifactError(CutpipeError):
    """An artifact folder is missing, incomplete, of the wrong kind or corrupt."""


class SchemaVersionError(ArtifactError):
    """An artifact was written with an unknown or newer schema version."""


class CalibrationError(CutpipeError):
    """A calibration session cannot identify what was asked of it."""


class OutputError(CutpipeError):
    """An ``-o``/``--out`` names something cutpipe must not replace (a user's file or folder)."""
