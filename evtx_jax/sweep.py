"""``python -m evtx_jax.sweep +vehicle=leaf [overrides]``: the exhaustive design sweep.

A thin Hydra entry point: compose the config, call :func:`evtx_jax.study.run_sweep`
with Hydra's run directory."""

from __future__ import annotations

import logging
import sys

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from .config import ConfigError
from .cycles import CycleError


@hydra.main(config_path="../conf", config_name="sweep", version_base="1.3")
def main(cfg: DictConfig):
    logging.getLogger("jax._src.xla_bridge").setLevel(logging.WARNING)
    from .study import run_sweep

    try:
        return run_sweep(cfg, HydraConfig.get().runtime.output_dir)["best"]["energy_kwh"]
    except (ConfigError, CycleError) as e:
        print(f"evtx-jax: error: {e}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
