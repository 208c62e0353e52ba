"""Shape-annotated array aliases used across rotorjax signatures."""

from jaxtyping import Array, ArrayLike, Bool, Float, Int

Scalar = Float[Array, ""]
ScalarLike = Float[ArrayLike, ""]
State = Float[Array, "4"]
"""State ``[u_x, u_x', u_y, u_y']`` in metres, primes being derivatives in ``tau = n t``."""
StateLike = Float[ArrayLike, "4"]
Poincare = Float[Array, "keep 4"]
Waveform = Float[Array, "samples 4"]
Taus = Float[Array, " samples"]
BoolScalar = Bool[Array, ""]
IntScalar = Int[Array, ""]

__all__ = [
    "Array",
    "ArrayLike",
    "BoolScalar",
    "IntScalar",
    "Poincare",
    "Scalar",
    "ScalarLike",
    "State",
    "StateLike",
    "Taus",
    "Waveform",
]
