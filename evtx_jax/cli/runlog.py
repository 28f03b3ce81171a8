"""The run's log file (``<run dir>/sweep.log``, ``evaluate.log``, ``optimize.log``).

Hydra opens ``<run dir>/<job name>.log`` for its job (``hydra/job_logging``'s file handler)
but nothing of the run went to it. :func:`run_log` copies what the command writes to the
console into that file, once: the standard streams are wrapped by a tee that writes through
to the console unchanged and sends every complete line to the ``evtx_jax.run`` logger, whose
only handlers are Hydra's file handlers (``propagate=False``: Hydra's console handler does not
repeat them). A line redrawn in place (a terminal's progress bar: ``\\r``) is logged in its
last state. :func:`log_only` writes a line to the file alone (the command line, the phases
and their times). With ``hydra/job_logging=disabled`` (no file handler) nothing is logged.
"""

from __future__ import annotations

import logging
import sys
from contextlib import contextmanager

__all__ = ["run_log", "log_only", "phases_line", "LOGGER"]

#: the logger of the run's lines
LOGGER = "evtx_jax.run"


class _Tee:
    """A text stream that writes through to ``stream`` and logs its complete lines."""

    def __init__(self, stream, logger: logging.Logger):
        self._stream, self._logger, self._buf = stream, logger, ""

    def write(self, s: str) -> int:
        n = self._stream.write(s)
        self._buf += s
        while "\n" in self._buf:
            line, self._buf = self._buf.split("\n", 1)
            self._log(line)
        return len(s) if n is None else n

    def _log(self, line: str) -> None:
        line = line.rsplit("\r", 1)[-1].rstrip()     # a line redrawn in place: its last state
        if line.strip():
            self._logger.info(line)

    def close_line(self) -> None:
        if self._buf:
            self._log(self._buf)
            self._buf = ""

    def __getattr__(self, name):            # isatty, fileno, encoding, flush, ...
        return getattr(self._stream, name)


def _file_handlers() -> list[logging.Handler]:
    return [h for h in logging.getLogger().handlers if isinstance(h, logging.FileHandler)]


def log_only(line: str) -> None:
    """Write ``line`` to the run's log file only (not the console)."""
    logging.getLogger(LOGGER).info(line)


@contextmanager
def run_log():
    """Within the block, the console's lines also go to the job's log file (see the module)."""
    logger = logging.getLogger(LOGGER)
    handlers = _file_handlers()
    old = (logger.handlers[:], logger.propagate, logger.level)
    logger.handlers[:] = handlers
    logger.propagate = False
    logger.setLevel(logging.INFO)
    if not handlers:
        logger.addHandler(logging.NullHandler())
    out, err = sys.stdout, sys.stderr
    tees = (_Tee(out, logger), _Tee(err, logger))
    sys.stdout, sys.stderr = tees
    try:
        yield logger
    finally:
        for t in tees:
            t.close_line()
        sys.stdout, sys.stderr = out, err
        logger.handlers[:], logger.propagate = old[0], old[1]
        logger.setLevel(old[2])
        for h in handlers:
            h.flush()


def phases_line(summary: dict) -> str | None:
    """``phases: problem 0.12 s, prefilter 0.40 s, ...`` of a summary's ``timing_s``."""
    t = summary.get("timing_s") if isinstance(summary, dict) else None
    if not isinstance(t, dict):
        return None
    ph = t.get("phases") if isinstance(t.get("phases"), dict) else {}
    parts = [f"{k} {v:.3f} s" for k, v in ph.items() if isinstance(v, (int, float))]
    # timing_s holds seconds, except the CPU use (cores: process CPU time / wall time)
    unit = lambda k: "cores" if k.startswith("cpu_use") else "s"  # noqa: E731
    rest = [f"{k} {v:.3f} {unit(k)}" for k, v in t.items()
            if k != "phases" and isinstance(v, (int, float)) and not isinstance(v, bool)]
    return ("phases: " + ", ".join(parts) + "; " if parts else "") + "timing: " + ", ".join(rest)
