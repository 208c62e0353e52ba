import matplotlib

matplotlib.use("Agg")

import jax  # noqa: E402

import rotorjax  # noqa: E402,F401  (importing rotorjax enables float64)

jax.config.update("jax_enable_x64", True)
