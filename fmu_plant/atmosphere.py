"""Exponential atmosphere and quadratic speed-of-sound fit of the winged-cone model.

Sources: Marrison & Stengel 1998; Wang & Stengel 2000 (App. A). Valid for the
high-altitude hypersonic cruise the model is written for, not a standard atmosphere.
"""

#: Sea-level density of the exponential fit [slug/ft^3].
SEA_LEVEL_DENSITY = 0.00238
#: Density scale height [ft].
DENSITY_SCALE_HEIGHT = 24000.0
#: Speed-of-sound fit a(h) = A2 h^2 + A1 h + A0 [ft/s], h in ft.
SOUND_SPEED_A2 = 8.99e-9    # 1/(ft s)
SOUND_SPEED_A1 = -9.16e-4   # 1/s
SOUND_SPEED_A0 = 996.0      # ft/s


def density(h, ops):
    """Air density rho(h) [slug/ft^3] at altitude ``h`` [ft]."""
    return SEA_LEVEL_DENSITY * ops.exp(-h / DENSITY_SCALE_HEIGHT)


def speed_of_sound(h):
    """Speed of sound a(h) [ft/s] at altitude ``h`` [ft]."""
    return (SOUND_SPEED_A2 * h + SOUND_SPEED_A1) * h + SOUND_SPEED_A0
