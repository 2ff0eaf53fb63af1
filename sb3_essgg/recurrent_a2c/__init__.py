"""Recurrent A2C (thesis 5.2, eq. 12) for sequence policies; zoo name ``recurrent_a2c``."""

from sb3_essgg.recurrent_a2c.recurrent_a2c import RecurrentA2C

__all__ = ["RecurrentA2C"]
