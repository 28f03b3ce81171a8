"""The one runner of the Hydra entry points (``python -m evtx_jax.sweep``, ``.evaluate``,
``.optimize``): compose the config, run the study in Hydra's run directory (its lines also in the job's log file,
:mod:`evtx_jax.cli.runlog`), print a user
error as one line (exit code 2, :mod:`evtx_jax.cli.errors`), leave without the
interpreter's teardown once everything is written."""

from __future__ import annotations

import logging
import sys
from typing import Callable

from evtx_jax.cli.argerrors import hydra_errors
from evtx_jax.cli.errors import check_run_dir_overrides, cli_errors, fast_exit, write_error_summary
from evtx_jax.cli.runlog import log_only, phases_line, run_log
from evtx_jax.config.compose import CONF_DIR

__all__ = ["hydra_command"]


def hydra_command(config_name: str, study: Callable[[], Callable], result: Callable[[dict], float],
                  *, multirun_errors: bool = False, resume_hint: bool = False) -> Callable[[], None]:
    """The ``main()`` of an entry point over the config ``conf/<config_name>.yaml``.

    ``study()`` returns the study function ``(cfg, out_dir) -> summary`` (imported when the
    command runs, not when its module is imported); ``result(summary)`` is the value the
    Hydra job returns. ``multirun_errors``: a job of a multirun that fails on its config
    records the error in its summary.json and the other jobs go on; ``resume_hint``: Ctrl-C
    says how to resume from the checkpoints."""
    import hydra
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    @hydra.main(config_path=str(CONF_DIR), config_name=config_name, version_base="1.3")
    def _hydra_main(cfg):
        logging.getLogger("jax._src.xla_bridge").setLevel(logging.WARNING)
        hc = HydraConfig.get()

        def in_multirun(e) -> bool:
            # one job of a study without a result must not end the other jobs
            if multirun_errors and hc.mode == RunMode.MULTIRUN:
                write_error_summary(hc.runtime.output_dir, cfg, e)
                return True
            return False

        resume = (f"the chunks done are checkpointed: rerun the same command with "
                  f"hydra.run.dir={hc.runtime.output_dir} to resume") if resume_hint else ""
        with run_log():         # the console's lines also in <run dir>/<job>.log
            log_only(f"command: python -m evtx_jax.{config_name} {' '.join(sys.argv[1:])}")
            with cli_errors(on_error=in_multirun, interrupted=resume):
                summary = study()(cfg, hc.runtime.output_dir)
                line = phases_line(summary)
                if line:
                    log_only(line)
                return result(summary)
        return None

    def main():
        try:
            with cli_errors():
                check_run_dir_overrides(sys.argv[1:])
                with hydra_errors(sys.argv[1:]):     # Hydra's own errors in the one format
                    _hydra_main()
        except SystemExit as e:
            # an error or Ctrl-C (its line printed, its files written): leave the same way,
            # without waiting for a background compilation (studies.common.WarmUp)
            if e.code is None or isinstance(e.code, int):
                fast_exit(e.code or 0)
            raise
        fast_exit(0)        # everything is written: skip the interpreter's teardown

    main.hydra_main = _hydra_main
    return main
