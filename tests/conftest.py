import matplotlib

matplotlib.use("Agg")

import rotorjax  # noqa: E402,F401  (enables float64 before any test builds arrays)
