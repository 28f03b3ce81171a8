"""Test configuration: every test runs in float64 (references are float64);
the float32 default path is exercised by the CLI tests, which run in subprocesses."""

import jax

jax.config.update("jax_enable_x64", True)
