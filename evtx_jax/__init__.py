"""evtx-jax: JAX-accelerated control and design co-optimisation of EV transmissions."""

__version__ = "0.1.0"
