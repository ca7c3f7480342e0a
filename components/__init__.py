"""Physical components of pilecosim (each one an FMI-style unit with declared ports)."""
